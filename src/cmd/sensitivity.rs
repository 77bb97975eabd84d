//! `alignlab sensitivity`. (Placeholder: filled in by the sensitivity integration.)

use crate::cli::FigureArgs;

/// `alignlab sensitivity …`
pub fn main(_args: &FigureArgs) -> anyhow::Result<()> {
    Err(crate::load::BadInput("alignlab sensitivity is not built yet".into()).into())
}
