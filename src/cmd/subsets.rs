//! `alignlab subsets`. (Placeholder: filled in by the subsets integration.)

use crate::cli::FigureArgs;

/// `alignlab subsets …`
pub fn main(_args: &FigureArgs) -> anyhow::Result<()> {
    Err(crate::load::BadInput("alignlab subsets is not built yet".into()).into())
}
