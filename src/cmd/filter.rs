//! `alignlab filter`. (Placeholder: filled in by the filter integration.)

use crate::cli::FilterArgs;

/// `alignlab filter …`
pub fn main(_args: &FilterArgs) -> anyhow::Result<()> {
    Err(crate::load::BadInput("alignlab filter is not built yet".into()).into())
}
