//! `alignlab sweep`. (Placeholder: filled in by the sweep integration.)

use crate::cli::SweepArgs;

/// `alignlab sweep …`
pub fn main(_args: &SweepArgs) -> anyhow::Result<()> {
    Err(crate::load::BadInput("alignlab sweep is not built yet".into()).into())
}
