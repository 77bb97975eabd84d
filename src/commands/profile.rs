//! `alignlab profile`: its arguments in, its document and files out (see `alignlab_app::cmd::profile`).

use crate::cli::ProfileArgs;
use alignlab_app::cmd::profile::*;
use alignlab_app::load::BadInput;
use alignlab_scenario::profile_table::{attrottt_csv, export_table, table_csv, to_attrottt};
use std::fmt::Write as _;

/// `alignlab profile FILE [--case NAME] [--table FILE] [--attrottt FILE]`.
pub fn main(args: &ProfileArgs) -> anyhow::Result<()> {
    let a = alignlab_app::load::analysis_noting_model(&args.file, &args.set, true)?;
    let all = profiles(&a);
    if all.is_empty() {
        return Err(BadInput(format!(
            "{}: a {} analysis has no [profile] of its own (its profiles come from its families or its design)",
            args.file.display(),
            a.kind()
        ))
        .into());
    }
    let (name, p) = match &args.case {
        Some(c) => all.iter().find(|(n, _)| n == c).cloned().ok_or_else(|| {
            BadInput(format!(
                "--case {c:?}: no such profile in {} (its profiles: {})",
                args.file.display(),
                all.iter()
                    .map(|(n, _)| n.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?,
        None if all.len() == 1 => all[0].clone(),
        None => {
            return Err(BadInput(format!(
                "{}: several profiles ({}): choose one with --case",
                args.file.display(),
                all.iter()
                    .map(|(n, _)| n.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
            .into());
        }
    };
    // A table or a sequence of segments is written whole (it may run on past the
    // alignment's end): cut at a breakpoint, its rate there would be the held rate of the
    // piece before, not the rate of the piece that starts (the profile is right-continuous).
    let span = p.defined_until_s.unwrap_or(p.end_s).max(p.end_s);
    let table = export_table(&p.profile, span);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{name}: the alignment ends at {} s{}; the profile written runs to {span} s, as a table of {} rows ({}){}",
        p.end_s,
        p.revolutions
            .map(|r| format!(" ({r} revolution(s))"))
            .unwrap_or_else(|| " (a stated duration)".into()),
        table.rows.len(),
        table.column.name(),
        if table.exact { "" } else { ", sampled" }
    );
    if let Some(path) = &args.table {
        crate::output::write_file(path, table_csv(&table).as_bytes(), "--table", args.force)?;
        let _ = writeln!(
            s,
            "wrote {} (kind = \"tabulated\"; fly it for duration_s = {})",
            path.display(),
            p.end_s
        );
    }
    match to_attrottt(&p.profile, span) {
        Ok(rows) => {
            let _ = writeln!(s, "as PSINS attrottt rows: {} stage(s)", rows.len());
            if let Some(path) = &args.attrottt {
                crate::output::write_file(
                    path,
                    attrottt_csv(&rows).as_bytes(),
                    "--attrottt",
                    args.force,
                )?;
                let _ = writeln!(s, "wrote {} (kind = \"attrottt\")", path.display());
            }
        }
        Err(reason) if args.attrottt.is_some() => {
            return Err(BadInput(format!("--attrottt: {name}: {reason}")).into());
        }
        Err(reason) => {
            let _ = writeln!(s, "no attrottt rows: {reason}");
        }
    }
    crate::output::stdout(&s)
}
