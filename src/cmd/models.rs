//! `alignlab models`: the error models an analysis file can name.

use crate::cli::ModelsArgs;
use alignlab_model::ModelKind;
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
        let _ = writeln!(out, "{}{}", m.name, if i == 0 { " (default)" } else { "" });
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
    }
    crate::output::stdout(&out)
}
