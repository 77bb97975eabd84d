//! `alignlab models`: the error models an analysis file can name.

use crate::cli::ModelsArgs;
use alignlab_model::{ModelKind, NamedTarget};
use std::fmt::Write as _;

pub fn main(args: &ModelsArgs) -> anyhow::Result<()> {
    let infos: Vec<_> = ModelKind::all().iter().map(ModelKind::info).collect();
    if args.json {
        return crate::output::stdout_line(&serde_json::to_string_pretty(&infos)?);
    }
    let mut out = String::new();
    for (i, m) in infos.iter().enumerate() {
        if i > 0 {
            out.push('\n');
        }
        let _ = writeln!(
            out,
            "{}{}",
            m.name,
            if m.name == alignlab_scenario::DEFAULT_MODEL {
                " (default: a file that names no model runs under it)"
            } else {
                ""
            }
        );
        let _ = writeln!(out, "  {}", m.description);
        let _ = writeln!(out, "  frame:    {}", m.frame);
        let _ = writeln!(
            out,
            "  states:   {} ({})",
            m.states.join(" "),
            m.states.len()
        );
        let _ = writeln!(out, "  dynamic:  {}", m.dynamic_states.join(" "));
        let _ = writeln!(out, "  outputs:  {}", m.outputs.join(" "));
        let _ = writeln!(out, "  gyro azimuth: {}", m.gyro_azimuth);
    }
    let _ = writeln!(
        out,
        "\nnamed targets (the top-level `target`; also a state name or a combination of states \
         of one unit, e.g. target = \"phi_y + d_ox\"; docs/models.md says which model to choose):"
    );
    for t in NamedTarget::ALL {
        let _ = writeln!(out, "  {:<17} {}", t.name(), t.description());
    }
    crate::output::stdout(&out)
}
