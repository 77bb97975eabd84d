/// What can go wrong in an observability analysis.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObservabilityError {
    /// A numeric input is out of its domain.
    #[error("{key} = {found}: expected {expected}")]
    InvalidInput {
        /// Which input.
        key: &'static str,
        /// What would have been accepted.
        expected: &'static str,
        /// The value given.
        found: f64,
    },
    /// An input built for a different model than the one analysed.
    #[error("{key} is for another model: expected the states [{expected}], found [{found}]")]
    WrongModel {
        /// Which input.
        key: &'static str,
        /// The analysed model's states.
        expected: String,
        /// The states the input was built for.
        found: String,
    },
    /// No segment starts inside the profile.
    #[error(
        "no segment fits: first segment at {first_s} s, length {segment_s} s, profile ends at {end_s} s"
    )]
    NoSegments {
        /// First start, s.
        first_s: f64,
        /// Segment length, s.
        segment_s: f64,
        /// End of the profile, s.
        end_s: f64,
    },
    /// The SOM contains NaN or infinity (a bad linearisation point or profile).
    #[error("the stripped observability matrix is not finite (segment at {t_s} s)")]
    NotFinite {
        /// The first segment start with a non-finite entry.
        t_s: f64,
    },
    /// faer's SVD did not converge.
    #[error("the SVD of the stripped observability matrix did not converge")]
    SvdNoConvergence,
}
