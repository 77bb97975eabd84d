//! Objectives of a rotation profile and the fast path that computes them.
//!
//! # Fisher information along the profile
//! Measurements are taken at $t_k = k\,\Delta t$, $k = 1 \dots N$, $N = \lfloor T/\Delta t\rfloor$
//! (as in the filter crate). Linearised about the nominal trajectory from $X^\circ(0)$ (default:
//! the filter scenario's true state), the output sensitivity $\Sigma_k = \partial
//! y(t_k)/\partial X(0)$ (2 × 15, the sensitivity crate's Eq. 25 with the initial misalignments
//! included) gives the information of all 15 states
//!
//! $$ G = \frac{1}{\sigma^2}\sum_{k=1}^{N}\Sigma_k^T\Sigma_k
//!      = \frac{1}{\sigma^2}\sum_k \big(\sigma_{k,1}\sigma_{k,1}^T + \sigma_{k,2}\sigma_{k,2}^T\big), $$
//!
//! accumulated with one symmetric rank-2 update per sample (the two rows $\sigma_{k,i}$ of
//! $\Sigma_k$; upper triangle only) in a reusable [`Workspace`], no allocation per sample or
//! per profile. $\Sigma_k$ and the state sensitivity $S(t) = \partial x(t)/\partial X(0)$
//! (3 × 15, seven non-zero columns) come from one RK4 integration of the augmented system
//! (the sensitivity crate's closed-form tangents), which also yields the final transition rows
//! $\Psi_N$ needed for the bound at the end of the alignment.
//!
//! For the estimated subset e with prior $P_0 = D^2$, $D = \mathrm{diag}(\sigma_{0,e})$, the
//! prior-scaled (dimensionless) information is
//!
//! $$ \tilde J = I + D\,G_{ee}\,D = L L^T, \qquad J^{-1} = D\tilde J^{-1}D, $$
//!
//! and with $\psi_i$ the row of misalignment i of $\Psi_{N,ee}$:
//!
//! | objective | internal value (smaller is better) | display sign |
//! |---|---|---|
//! | `phi_y_bound` (default) | $\sqrt{\psi_y^T J^{-1}\psi_y} = \lVert L^{-1}D\psi_y\rVert$, rad | + |
//! | `phi_y_characteristic` | $-\big(\sum_k\sum_i \Sigma_{k,i\varphi_y}^2\big)^{1/2}$, rad/s per rad | − |
//! | `som_min_singular_value` | $-\sigma_{\min}(Q_s)$ | − |
//! | `som_condition_number` | $\sigma_{\max}(Q_s)/\sigma_{\min}(Q_s)$ | + |
//! | `phi_y_degree_of_observability` | $-\big(1 - \sqrt{(\tilde J^{-1})_{\varphi_y\varphi_y}}\big)$ | − |
//! | `d_optimality` | $-\log\det\tilde J = -2\sum\log L_{ii}$ | − |
//! | `a_optimality` | $\mathrm{tr}\,\tilde J^{-1}$ | + |
//! | `e_optimality` | $-\lambda_{\min}(\tilde J)$ | − |
//!
//! The displayed value is sign × internal (so the characteristic, σ_min, the degree of
//! observability, log det and λ_min are shown positive, larger being better). D-, A- and
//! E-optimality use the prior-scaled $\tilde J$ because the 15 states carry different units:
//! $\log\det\tilde J = \log\det J + \sum\log\sigma_{0,i}^2$ ranks profiles exactly as $\log\det J$
//! does, while the trace and the smallest eigenvalue of the unscaled J would be dominated by
//! whichever unit happens to be smallest. The characteristic here sums over the measurement
//! samples $t_1 \dots t_N$ (not $t_0 = 0$), i.e. it is $\sqrt{\sigma^2 G_{\varphi_y\varphi_y}}$.
//!
//! The SOM objectives are the observability crate's PWCS stripped observability matrix
//! (segments of `som_segment_s` from `som_first_s` to T, linearised at X = 0 as in Table 1),
//! decomposed in its reusable [`SomWorkspace`]; its rank uses the default tolerance
//! $\sigma_{\max}\max(m, n)\,\varepsilon$.

use crate::error::{SweepError, check_positive};
use alignlab_filter::FilterScenario;
use alignlab_model::{
    ALL_STATES, Kinematics, N_DYNAMIC, N_OUTPUTS, N_STATES, PlatformModel, RotationProfile, Site,
    State, StateSet, misalignment_rate,
};
use alignlab_observability::{ObservabilityProblem, SomWorkspace, TolerancePolicy, segment_starts};
use alignlab_sensitivity::tangent::{ACTIVE_COLUMNS, N_ACTIVE, dynamics_tangent, output_jacobian};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

type M15 = SMatrix<f64, N_STATES, N_STATES>;
/// Row length of the accumulated information: 15 padded to 16 so rows split into whole
/// 4-wide SIMD lanes.
const PAD: usize = 16;
/// $\sum_k \Sigma_k^T\Sigma_k$, upper triangle valid (rows padded to [`PAD`]).
type Gram = [[f64; PAD]; N_STATES];
type V15 = SVector<f64, N_STATES>;
/// x (column 0) and the seven active columns of S (module docs of the sensitivity crate).
type Augmented = SMatrix<f64, N_DYNAMIC, { 1 + N_ACTIVE }>;

/// One objective (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectiveKind {
    /// Cramér-Rao bound (1σ) of φy at the end of the alignment, rad. The default.
    PhiYBound,
    /// φy's output-sensitivity characteristic (Frobenius norm over the samples).
    PhiYCharacteristic,
    /// Smallest singular value of the SOM.
    SomMinSingularValue,
    /// Condition number of the SOM.
    SomConditionNumber,
    /// φy's degree of observability, 1 − σ_post/σ_prior of φy(0).
    PhiYDegreeOfObservability,
    /// log det of the prior-scaled Fisher information.
    DOptimality,
    /// Trace of the inverse prior-scaled Fisher information.
    AOptimality,
    /// Smallest eigenvalue of the prior-scaled Fisher information.
    EOptimality,
}

impl ObjectiveKind {
    /// Every objective, in a fixed order.
    pub const ALL: [Self; 8] = [
        Self::PhiYBound,
        Self::PhiYCharacteristic,
        Self::SomMinSingularValue,
        Self::SomConditionNumber,
        Self::PhiYDegreeOfObservability,
        Self::DOptimality,
        Self::AOptimality,
        Self::EOptimality,
    ];

    /// The name used in files (`phi_y_bound`, ...).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::PhiYBound => "phi_y_bound",
            Self::PhiYCharacteristic => "phi_y_characteristic",
            Self::SomMinSingularValue => "som_min_singular_value",
            Self::SomConditionNumber => "som_condition_number",
            Self::PhiYDegreeOfObservability => "phi_y_degree_of_observability",
            Self::DOptimality => "d_optimality",
            Self::AOptimality => "a_optimality",
            Self::EOptimality => "e_optimality",
        }
    }

    /// Display value = sign × internal value (internal: smaller is better).
    #[must_use]
    pub fn display_sign(self) -> f64 {
        match self {
            Self::PhiYBound | Self::SomConditionNumber | Self::AOptimality => 1.0,
            _ => -1.0,
        }
    }

    /// The SI unit of the displayed value.
    #[must_use]
    pub fn unit(self) -> &'static str {
        match self {
            Self::PhiYBound => "rad",
            Self::PhiYCharacteristic => "(rad/s)/rad",
            _ => "1",
        }
    }

    /// The internal (smaller is better) value in `o`, if computed.
    #[must_use]
    pub fn internal(self, o: &Objectives) -> Option<f64> {
        let v = match self {
            Self::PhiYBound => o.phi_y_bound,
            Self::PhiYCharacteristic => o.phi_y_characteristic,
            Self::SomMinSingularValue => o.som_min_singular_value,
            Self::SomConditionNumber => o.som_condition_number,
            Self::PhiYDegreeOfObservability => o.phi_y_degree_of_observability,
            Self::DOptimality => o.d_optimality,
            Self::AOptimality => o.a_optimality,
            Self::EOptimality => o.e_optimality,
        }?;
        Some(self.display_sign() * v)
    }

    /// The displayed value in `o`, if computed.
    #[must_use]
    pub fn display(self, o: &Objectives) -> Option<f64> {
        self.internal(o).map(|v| v * self.display_sign())
    }
}

/// The objectives of one profile (display values, SI). `None` where not requested.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Objectives {
    /// End of the alignment T (the last sample time), s.
    pub final_time_s: f64,
    /// Number of measurement samples N.
    pub samples: usize,
    /// Cramér-Rao bound (1σ) of φx at T, rad (if φx is estimated).
    pub phi_x_bound: Option<f64>,
    /// Cramér-Rao bound (1σ) of φy at T, rad.
    pub phi_y_bound: Option<f64>,
    /// Cramér-Rao bound (1σ) of φz at T, rad (if φz is estimated).
    pub phi_z_bound: Option<f64>,
    /// Cramér-Rao bound (1σ) of φy(0), rad.
    pub phi_y_initial_bound: Option<f64>,
    /// φy's output-sensitivity characteristic, (rad/s)/rad.
    pub phi_y_characteristic: Option<f64>,
    /// 1 − σ_post/σ_prior of φy(0).
    pub phi_y_degree_of_observability: Option<f64>,
    /// log det J̃.
    pub d_optimality: Option<f64>,
    /// tr J̃⁻¹.
    pub a_optimality: Option<f64>,
    /// λ_min(J̃).
    pub e_optimality: Option<f64>,
    /// σ_min of the SOM.
    pub som_min_singular_value: Option<f64>,
    /// σ_max/σ_min of the SOM (`None` if σ_min = 0).
    pub som_condition_number: Option<f64>,
    /// Numerical rank of the SOM (default tolerance).
    pub som_rank: Option<usize>,
}

impl Objectives {
    /// The display value of `kind`.
    #[must_use]
    pub fn get(&self, kind: ObjectiveKind) -> Option<f64> {
        kind.display(self)
    }
}

/// How profiles are evaluated: site, estimated states, linearisation point, priors, noise,
/// sampling and which objectives to compute. SI.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalSettings {
    /// Latitude, rad.
    pub latitude: f64,
    /// The estimated states (must include φy).
    pub estimated: Vec<State>,
    /// The nominal X(0) the information is linearised about (Eq. 18 order).
    pub nominal: [f64; N_STATES],
    /// Prior 1σ of X(0) (only the estimated entries are used; those must be > 0).
    pub prior_sigma: [f64; N_STATES],
    /// Measurement noise 1σ per output, rad/s.
    pub noise_sigma: f64,
    /// Sampling interval Δt, s.
    pub sample_interval_s: f64,
    /// RK4 steps per sampling interval.
    pub substeps: usize,
    /// First PWCS segment start, s (the paper: 2 s).
    pub som_first_s: f64,
    /// PWCS segment length, s (the paper: 2 s).
    pub som_segment_s: f64,
    /// Objectives computed besides the φy bound (which is always computed).
    pub compute: Vec<ObjectiveKind>,
}

impl Default for EvalSettings {
    /// The filter crate's [`FilterScenario::default`] (45°, truth as nominal, its priors,
    /// 0.01 °/h, 1 Hz, 1 RK4 step per interval), all 15 states, the paper's 2 s segments
    /// from 2 s, and every objective.
    fn default() -> Self {
        let sc = FilterScenario::default();
        Self {
            latitude: sc.model.site.latitude(),
            estimated: ALL_STATES.to_vec(),
            nominal: sc.truth,
            prior_sigma: sc.prior_sigma,
            noise_sigma: sc.noise_sigma,
            sample_interval_s: sc.sample_interval,
            substeps: sc.filter_substeps,
            som_first_s: 2.0,
            som_segment_s: 2.0,
            compute: ObjectiveKind::ALL.to_vec(),
        }
    }
}

impl EvalSettings {
    /// The defaults computing only the φy bound (the benchmark's fast path).
    #[must_use]
    pub fn bound_only() -> Self {
        Self {
            compute: vec![ObjectiveKind::PhiYBound],
            ..Self::default()
        }
    }
}

/// Validated settings, ready to evaluate profiles.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluator {
    site: Site,
    set: StateSet,
    idx: [usize; N_STATES],
    n: usize,
    /// Position of φx, φy, φz in the subset.
    phi_pos: [Option<usize>; N_DYNAMIC],
    nominal: [f64; N_STATES],
    sd: [f64; N_STATES],
    weight: f64,
    interval_s: f64,
    substeps: usize,
    som_first_s: f64,
    som_segment_s: f64,
    want: [bool; 8],
}

/// Reusable storage for evaluations (one per thread).
pub struct Workspace {
    g: Gram,
    som: SomWorkspace,
}

impl std::fmt::Debug for Workspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Workspace").finish_non_exhaustive()
    }
}

impl Default for Workspace {
    fn default() -> Self {
        Self {
            g: [[0.0; PAD]; N_STATES],
            som: SomWorkspace::default(),
        }
    }
}

/// One point of a bound-versus-time curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Time, s.
    pub t_s: f64,
    /// Commanded rate ω(t), rad/s.
    pub rate: f64,
    /// Cramér-Rao bound (1σ) of φy at t from the samples up to t, rad.
    pub phi_y_bound: f64,
}

struct Integrator<'a> {
    profile: &'a RotationProfile,
    w: f64,
    vz: f64,
    nominal: [f64; N_STATES],
}

impl Integrator<'_> {
    #[inline]
    fn kinematics(&self, t: f64) -> Kinematics {
        let (s, c) = self.profile.azimuth(t).sin_cos();
        Kinematics {
            sin_azimuth: s,
            cos_azimuth: c,
            horizontal_earth_rate: self.w,
            vertical_rate: self.profile.rate(t) + self.vz,
        }
    }

    #[inline]
    fn full(&self, z: &Augmented) -> [f64; N_STATES] {
        let mut full = self.nominal;
        full[..N_DYNAMIC].copy_from_slice(&[z[(0, 0)], z[(1, 0)], z[(2, 0)]]);
        full
    }

    /// The augmented derivative (Eqs. 23, 26), as the sensitivity crate's integrator.
    #[inline]
    fn derivative(&self, z: &Augmented, k: &Kinematics) -> Augmented {
        let full = self.full(z);
        let f = misalignment_rate(&full, k);
        let (fx, fa) = dynamics_tangent(&full, k);
        let mut d = Augmented::zeros();
        d.set_column(0, &nalgebra::Vector3::from(f));
        d.fixed_columns_mut::<N_ACTIVE>(1)
            .copy_from(&(fx * z.fixed_columns::<N_ACTIVE>(1)));
        d.fixed_columns_mut::<4>(1 + N_DYNAMIC)
            .zip_apply(&fa, |d, a| *d += a);
        d
    }

    /// The kinematics at `t`, near a time whose kinematics `k0` and azimuth `a0` are known:
    /// sin and cos of A(t) by the angle-addition formulas with a Taylor series of the small
    /// increment δ = A(t) − a0, saving one `sin_cos` per RK4 step (14 % of the profile
    /// evaluation). Through δ⁸ the series' first omitted term is δ⁹/9! < 1e-20 for
    /// |δ| ≤ 0.05 rad, below round-off; larger increments fall back to `sin_cos`.
    #[inline]
    fn kinematics_near(&self, k0: &Kinematics, a0: f64, t: f64) -> Kinematics {
        let d = self.profile.azimuth(t) - a0;
        if d.abs() > 0.05 {
            return self.kinematics(t);
        }
        let d2 = d * d;
        let sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0)));
        let cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0)));
        Kinematics {
            sin_azimuth: k0.sin_azimuth * cd + k0.cos_azimuth * sd,
            cos_azimuth: k0.cos_azimuth * cd - k0.sin_azimuth * sd,
            horizontal_earth_rate: self.w,
            vertical_rate: self.profile.rate(t) + self.vz,
        }
    }

    #[inline]
    fn step(&self, z: &mut Augmented, k0: &Kinematics, t0: f64, t1: f64) -> Kinematics {
        let h = t1 - t0;
        // The midpoint from the start (no drift: the end point is computed exactly).
        let km = self.kinematics_near(k0, self.profile.azimuth(t0), t0 + 0.5 * h);
        let k1 = self.kinematics(t1);
        let d1 = self.derivative(z, k0);
        let d2 = self.derivative(&(*z + d1 * (0.5 * h)), &km);
        let d3 = self.derivative(&(*z + d2 * (0.5 * h)), &km);
        let d4 = self.derivative(&(*z + d3 * h), &k1);
        *z += (d1 + (d2 + d3) * 2.0 + d4) * (h / 6.0);
        k1
    }

    /// Σ (2 × 15) at z as two rows.
    #[inline]
    fn output_rows(&self, z: &Augmented, k: &Kinematics) -> [[f64; N_STATES]; N_OUTPUTS] {
        let full = self.full(z);
        let jac = output_jacobian(&full, k);
        let hx = jac.fixed_columns::<N_DYNAMIC>(0).into_owned();
        let through = hx * z.fixed_columns::<N_ACTIVE>(1);
        let mut rows = [[0.0; N_STATES]; N_OUTPUTS];
        for (i, row) in rows.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate().skip(N_DYNAMIC) {
                *v = jac[(i, j)];
            }
            for (c, s) in ACTIVE_COLUMNS.iter().enumerate() {
                row[s.index()] += through[(i, c)];
            }
        }
        rows
    }
}

/// S (3 × 15) from the augmented state.
fn state_sensitivity(z: &Augmented) -> SMatrix<f64, N_DYNAMIC, N_STATES> {
    let mut s = SMatrix::<f64, N_DYNAMIC, N_STATES>::zeros();
    for (c, state) in ACTIVE_COLUMNS.iter().enumerate() {
        s.set_column(state.index(), &z.column(1 + c));
    }
    s
}

impl Evaluator {
    /// Validate `settings`.
    ///
    /// # Errors
    /// A bad latitude, an empty or repeated state list, a list without φy, non-finite
    /// nominal values, a non-positive prior σ of an estimated state, noise or interval, zero
    /// or more than 1000 substeps, bad segment settings.
    pub fn new(settings: &EvalSettings) -> Result<Self, SweepError> {
        let site = Site::new(settings.latitude)?;
        let set = StateSet::from_states(&settings.estimated)?;
        if !set.contains(State::PhiY) {
            return Err(SweepError::InvalidStateSet {
                key: "settings.estimated".into(),
                expected: "a state set that includes phi_y (every objective is about φy)".into(),
                found: set.names().join(" "),
            });
        }
        for (i, v) in settings.nominal.iter().enumerate() {
            crate::error::check_finite(&format!("settings.nominal.{}", ALL_STATES[i].name()), *v)?;
        }
        let mut idx = [0usize; N_STATES];
        let mut sd = [1.0f64; N_STATES];
        let mut phi_pos = [None; N_DYNAMIC];
        let mut n = 0;
        for s in set.iter() {
            idx[n] = s.index();
            sd[n] = check_positive(
                &format!("settings.prior_sigma.{}", s.name()),
                settings.prior_sigma[s.index()],
            )?;
            if s.index() < N_DYNAMIC {
                phi_pos[s.index()] = Some(n);
            }
            n += 1;
        }
        let noise = check_positive("settings.noise_sigma", settings.noise_sigma)?;
        let interval = check_positive("settings.sample_interval_s", settings.sample_interval_s)?;
        if settings.substeps == 0 || settings.substeps > 1000 {
            return Err(SweepError::InvalidCount {
                key: "settings.substeps".into(),
                expected: "1 to 1000 RK4 steps per sampling interval".into(),
                found: settings.substeps,
            });
        }
        check_positive("settings.som_segment_s", settings.som_segment_s)?;
        if !(settings.som_first_s.is_finite() && settings.som_first_s >= 0.0) {
            return Err(SweepError::InvalidValue {
                key: "settings.som_first_s".into(),
                expected: "a finite time ≥ 0 s".into(),
                found: settings.som_first_s,
            });
        }
        let mut want = [false; 8];
        want[0] = true;
        for k in &settings.compute {
            want[ObjectiveKind::ALL.iter().position(|a| a == k).unwrap_or(0)] = true;
        }
        Ok(Self {
            site,
            set,
            idx,
            n,
            phi_pos,
            nominal: settings.nominal,
            sd,
            weight: 1.0 / (noise * noise),
            interval_s: interval,
            substeps: settings.substeps,
            som_first_s: settings.som_first_s,
            som_segment_s: settings.som_segment_s,
            want,
        })
    }

    fn wants(&self, k: ObjectiveKind) -> bool {
        self.want[ObjectiveKind::ALL.iter().position(|a| *a == k).unwrap_or(0)]
    }

    /// The estimated states.
    #[must_use]
    pub fn state_set(&self) -> StateSet {
        self.set
    }

    /// The site.
    #[must_use]
    pub fn site(&self) -> Site {
        self.site
    }

    /// Number of samples $N = \lfloor T/\Delta t\rfloor$ of an alignment lasting `end_s`.
    #[must_use]
    pub fn sample_count(&self, end_s: f64) -> usize {
        let r = end_s / self.interval_s;
        if r.is_finite() && r >= 0.0 {
            (r + 1e-9).floor() as usize
        } else {
            0
        }
    }

    /// The sample times $t_1 \dots t_N$ for an alignment lasting `end_s`.
    #[must_use]
    pub fn sample_times(&self, end_s: f64) -> Vec<f64> {
        (1..=self.sample_count(end_s))
            .map(|k| k as f64 * self.interval_s)
            .collect()
    }

    /// Integrate over the samples, accumulating $\sum\Sigma^T\Sigma$
    /// into `g` and calling `visit(t_k, g, z)` after each sample; returns the final z.
    fn integrate<V>(
        &self,
        g: &mut Gram,
        profile: &RotationProfile,
        samples: usize,
        mut visit: V,
    ) -> Result<Augmented, SweepError>
    where
        V: FnMut(f64, &Gram, &Augmented) -> Result<(), SweepError>,
    {
        *g = [[0.0; PAD]; N_STATES];
        let integ = Integrator {
            profile,
            w: self.site.horizontal_earth_rate(),
            vz: self.site.vertical_earth_rate(),
            nominal: self.nominal,
        };
        let mut z = Augmented::zeros();
        for i in 0..N_DYNAMIC {
            z[(i, 0)] = self.nominal[i];
            z[(i, 1 + i)] = 1.0;
        }
        let mut kin = integ.kinematics(0.0);
        let m = self.substeps;
        let dt = self.interval_s;
        let h = dt / m as f64;
        for k in 1..=samples {
            let t_prev = (k - 1) as f64 * dt;
            let t_next = k as f64 * dt;
            for j in 0..m {
                let t0 = t_prev + j as f64 * h;
                let t1 = if j + 1 == m {
                    t_next
                } else {
                    t_prev + (j + 1) as f64 * h
                };
                kin = integ.step(&mut z, &kin, t0, t1);
            }
            let [r0, r1] = integ.output_rows(&z, &kin);
            // Symmetric rank-2 update of the upper triangle, each row from the 4-aligned
            // column at or below the diagonal (entries left of the diagonal are never read).
            let mut p0 = [0.0; PAD];
            let mut p1 = [0.0; PAD];
            p0[..N_STATES].copy_from_slice(&r0);
            p1[..N_STATES].copy_from_slice(&r1);
            for i in 0..N_STATES {
                let (a, b) = (p0[i], p1[i]);
                let from = i & !3;
                let row = &mut g[i][from..];
                for ((gj, x), y) in row.iter_mut().zip(&p0[from..]).zip(&p1[from..]) {
                    *gj += a * x + b * y;
                }
            }
            visit(t_next, g, &z)?;
        }
        if !z.iter().all(|v| v.is_finite()) || !g.iter().flatten().all(|v| v.is_finite()) {
            return Err(SweepError::NonFinite {
                what: "output sensitivity",
            });
        }
        Ok(z)
    }

    /// $\tilde J$ (subset first, identity padding) and its Cholesky factor.
    fn scaled_information(
        &self,
        g: &Gram,
    ) -> Result<(M15, nalgebra::Cholesky<f64, nalgebra::Const<N_STATES>>), SweepError> {
        let mut jt = M15::identity();
        for a in 0..self.n {
            for b in a..self.n {
                let (i, j) = (self.idx[a], self.idx[b]);
                let gij = if i <= j { g[i][j] } else { g[j][i] };
                let v = self.weight * gij * self.sd[a] * self.sd[b];
                jt[(a, b)] += v;
                if a != b {
                    jt[(b, a)] += v;
                }
            }
        }
        let chol = jt.cholesky().ok_or(SweepError::NonFinite {
            what: "Cholesky factor of the Fisher information",
        })?;
        Ok((jt, chol))
    }

    /// The final-time bound of misalignment `i` from the factor and the final z.
    fn final_bound(&self, l: &M15, z: &Augmented, i: usize) -> Result<Option<f64>, SweepError> {
        if self.phi_pos[i].is_none() {
            return Ok(None);
        }
        let s = state_sensitivity(z);
        let mut psi = V15::zeros();
        for a in 0..self.n {
            psi[a] = s[(i, self.idx[a])] * self.sd[a];
        }
        let w = l
            .solve_lower_triangular(&psi)
            .ok_or(SweepError::NonFinite {
                what: "triangular solve",
            })?;
        Ok(Some(w.norm()))
    }

    /// Evaluate the objectives of `profile` over an alignment ending at `end_s`.
    ///
    /// # Errors
    /// [`SweepError::NotEnoughData`] if the alignment is shorter than one sampling
    /// interval; [`SweepError::NonFinite`] if the integration overflows; SOM errors.
    pub fn evaluate(
        &self,
        ws: &mut Workspace,
        profile: &RotationProfile,
        end_s: f64,
    ) -> Result<Objectives, SweepError> {
        let samples = self.sample_count(end_s);
        if samples == 0 {
            return Err(SweepError::NotEnoughData {
                what: "measurement samples",
                expected: format!(
                    "an alignment of at least one sampling interval ({} s), it lasts {end_s} s",
                    self.interval_s
                ),
                found: 0,
            });
        }
        let z = self.integrate(&mut ws.g, profile, samples, |_, _, _| Ok(()))?;
        let (jt, chol) = self.scaled_information(&ws.g)?;
        let l = chol.l();
        let mut o = Objectives {
            final_time_s: samples as f64 * self.interval_s,
            samples,
            phi_x_bound: self.final_bound(&l, &z, 0)?,
            phi_y_bound: self.final_bound(&l, &z, 1)?,
            phi_z_bound: self.final_bound(&l, &z, 2)?,
            ..Objectives::default()
        };
        let py = self.phi_pos[1].unwrap_or(0);
        let mut e = V15::zeros();
        e[py] = 1.0;
        let w = l.solve_lower_triangular(&e).ok_or(SweepError::NonFinite {
            what: "triangular solve",
        })?;
        let rel = w.norm();
        o.phi_y_initial_bound = Some(rel * self.sd[py]);
        o.phi_y_degree_of_observability = Some(1.0 - rel);
        o.phi_y_characteristic = Some(ws.g[1][1].sqrt());
        o.d_optimality = Some(2.0 * (0..self.n).map(|a| l[(a, a)].ln()).sum::<f64>());
        if self.wants(ObjectiveKind::AOptimality) {
            let inv = chol.inverse();
            o.a_optimality = Some((0..self.n).map(|a| inv[(a, a)]).sum());
        }
        if self.wants(ObjectiveKind::EOptimality) {
            // Pad the unused block above every eigenvalue of the subset block (its trace
            // bounds them), so the smallest eigenvalue is the subset's.
            let mut padded = jt;
            let pad = (0..self.n).map(|a| jt[(a, a)]).sum::<f64>() + 1.0;
            for a in self.n..N_STATES {
                padded[(a, a)] = pad;
            }
            o.e_optimality = Some(padded.symmetric_eigenvalues().min());
        }
        if self.wants(ObjectiveKind::SomMinSingularValue)
            || self.wants(ObjectiveKind::SomConditionNumber)
        {
            let model = PlatformModel::new(self.site, profile.clone());
            let mut problem = ObservabilityProblem::new(segment_starts(
                self.som_first_s,
                self.som_segment_s,
                end_s,
            )?);
            problem.states = self.set;
            let rows = problem.segment_starts.len() * N_OUTPUTS * self.n;
            let (s, _) = ws.som.decompose(&model, &problem)?;
            let smax = s.first().copied().unwrap_or(0.0);
            let smin = s.last().copied().unwrap_or(0.0);
            let tol = TolerancePolicy::Default.threshold(smax, rows, self.n);
            o.som_rank = Some(s.iter().filter(|v| **v > tol).count());
            o.som_min_singular_value = Some(smin);
            // A singular SOM has no finite condition number: `None`, with the rank telling.
            o.som_condition_number = (smin > 0.0).then(|| smax / smin);
        }
        Ok(o)
    }

    /// The φy bound at every `stride`-th sample time (and the last), from the samples up to
    /// then, with ω(t): the bound-versus-time curve of a profile.
    ///
    /// # Errors
    /// As [`Evaluator::evaluate`]; a zero stride.
    pub fn bound_curve(
        &self,
        ws: &mut Workspace,
        profile: &RotationProfile,
        end_s: f64,
        stride: usize,
    ) -> Result<Vec<CurvePoint>, SweepError> {
        if stride == 0 {
            return Err(SweepError::InvalidCount {
                key: "curve_stride".into(),
                expected: "at least 1".into(),
                found: 0,
            });
        }
        let samples = self.sample_count(end_s);
        let mut out = Vec::with_capacity(samples / stride + 2);
        out.push(CurvePoint {
            t_s: 0.0,
            rate: profile.rate(0.0),
            phi_y_bound: self.sd[self.phi_pos[1].unwrap_or(0)],
        });
        let mut k = 0usize;
        let mut g = ws.g;
        self.integrate(&mut g, profile, samples, |t, g, z| {
            k += 1;
            if k.is_multiple_of(stride) || k == samples {
                let (_, chol) = self.scaled_information(g)?;
                let b = self.final_bound(&chol.l(), z, 1)?.unwrap_or(f64::NAN);
                out.push(CurvePoint {
                    t_s: t,
                    rate: profile.rate(t),
                    phi_y_bound: b,
                });
            }
            Ok(())
        })?;
        ws.g = g;
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alignlab_filter::information_analysis;
    use alignlab_observability::analyze;

    /// The fast path equals the filter crate's Fisher analysis: the same RK4 arithmetic in
    /// a different order (one continuous integration against per-interval step Jacobians
    /// multiplied up), so agreement to round-off amplified by the Cholesky of a matrix with
    /// condition ~1e10: 1e-7 relative on the bounds.
    #[test]
    fn bounds_agree_with_the_filter_crate() {
        let settings = EvalSettings::default();
        let ev = Evaluator::new(&settings).unwrap();
        let mut ws = Workspace::default();
        for profile in [RotationProfile::scheme_ii(), RotationProfile::scheme_i()] {
            let o = ev.evaluate(&mut ws, &profile, 360.0).unwrap();
            let model = PlatformModel::new(ev.site(), profile.clone());
            let info = information_analysis(
                &model,
                &settings.nominal,
                &ev.sample_times(360.0),
                settings.noise_sigma,
                settings.substeps,
            )
            .unwrap();
            let b = info.bound(StateSet::all(), &settings.prior_sigma).unwrap();
            let fs = b.final_sigma();
            for (i, ours) in [o.phi_x_bound, o.phi_y_bound, o.phi_z_bound]
                .iter()
                .enumerate()
            {
                let ours = ours.unwrap();
                assert!(
                    (ours - fs[i]).abs() <= 1e-7 * fs[i],
                    "phi {i}: {ours} vs {}",
                    fs[i]
                );
            }
            let dof = b.degree_of_observability()[1];
            let ours = o.phi_y_degree_of_observability.unwrap();
            assert!((ours - dof).abs() <= 1e-9, "{ours} vs {dof}");
            // log det J̃ from the filter's J^{-1}: J̃^{-1} = D^{-1} J^{-1} D^{-1} (scaled first:
            // J^{-1} itself spans 20 orders of magnitude).
            let sd = settings.prior_sigma;
            let jt_inv = nalgebra::DMatrix::from_fn(15, 15, |i, j| {
                b.initial_covariance[(i, j)] / (sd[i] * sd[j])
            });
            let d: f64 = -jt_inv
                .cholesky()
                .unwrap()
                .l()
                .diagonal()
                .iter()
                .map(|v| 2.0 * v.ln())
                .sum::<f64>();
            assert!(
                (o.d_optimality.unwrap() - d).abs() <= 1e-6 * d.abs(),
                "{} vs {d}",
                o.d_optimality.unwrap()
            );
            let a: f64 = (0..15)
                .map(|i| b.initial_covariance[(i, i)] / settings.prior_sigma[i].powi(2))
                .sum();
            assert!((o.a_optimality.unwrap() - a).abs() <= 1e-7 * a);
            // λ_min(J̃) ≥ 1 because J̃ = I + DGD.
            assert!(o.e_optimality.unwrap() >= 1.0 - 1e-9);
        }
    }

    /// The SOM objectives are the observability crate's analysis of the same profile.
    #[test]
    fn som_objectives_agree_with_the_observability_crate() {
        let ev = Evaluator::new(&EvalSettings::default()).unwrap();
        let mut ws = Workspace::default();
        for (profile, rank) in [
            (RotationProfile::scheme_ii(), 15),
            (RotationProfile::scheme_i(), 12),
        ] {
            let o = ev.evaluate(&mut ws, &profile, 360.0).unwrap();
            let model = PlatformModel::new(ev.site(), profile);
            let a = analyze(
                &model,
                &ObservabilityProblem::new(segment_starts(2.0, 2.0, 360.0).unwrap()),
            )
            .unwrap();
            assert_eq!(o.som_rank, Some(a.rank));
            assert_eq!(a.rank, rank);
            let smin = *a.singular_values.last().unwrap();
            assert_eq!(o.som_min_singular_value, Some(smin));
            assert_eq!(o.som_condition_number, Some(a.condition_number));
        }
    }

    /// The characteristic equals the sensitivity crate's on the samples t₁ … t_N (its
    /// sample-sum norm), to round-off of the same arithmetic.
    #[test]
    fn characteristic_agrees_with_the_sensitivity_crate() {
        use alignlab_sensitivity::{ColumnSquares, OutputGrid, for_each_output_sensitivity};
        let settings = EvalSettings::default();
        let ev = Evaluator::new(&settings).unwrap();
        let mut ws = Workspace::default();
        let profile = RotationProfile::scheme_ii();
        let o = ev.evaluate(&mut ws, &profile, 360.0).unwrap();
        let model = PlatformModel::new(ev.site(), profile);
        let grid = OutputGrid::new(1.0, 1.0, 360, 1).unwrap();
        let mut acc = ColumnSquares::default();
        for_each_output_sensitivity(&model, &settings.nominal, &grid, |_, _, s| acc.add(s))
            .unwrap();
        let c = acc.sums()[1].sqrt();
        let ours = o.phi_y_characteristic.unwrap();
        assert!((ours - c).abs() <= 1e-10 * c, "{ours} vs {c}");
    }

    /// The last point of the bound curve is the final bound, and the bound never grows
    /// with more data (up to round-off).
    #[test]
    fn bound_curve_ends_at_the_bound_and_decreases() {
        let ev = Evaluator::new(&EvalSettings::bound_only()).unwrap();
        let mut ws = Workspace::default();
        let p = RotationProfile::scheme_ii();
        let o = ev.evaluate(&mut ws, &p, 360.0).unwrap();
        let c = ev.bound_curve(&mut ws, &p, 360.0, 7).unwrap();
        let last = c.last().unwrap();
        assert_eq!(last.t_s, 360.0);
        assert!((last.phi_y_bound - o.phi_y_bound.unwrap()).abs() <= 1e-12 * last.phi_y_bound);
        assert!(c.first().unwrap().phi_y_bound > last.phi_y_bound);
        assert!(ev.bound_curve(&mut ws, &p, 360.0, 0).is_err());
    }

    /// The Taylor/angle-addition kinematics equal `sin_cos` to round-off over the whole range
    /// where they are used (|δ| ≤ 0.05 rad), for a fast ramp that crosses every quadrant.
    #[test]
    fn kinematics_near_equals_sin_cos() {
        let profile = RotationProfile::ramp(1.0_f64.to_radians(), 0.05_f64.to_radians()).unwrap();
        let integ = Integrator {
            profile: &profile,
            w: 5e-5,
            vz: 5e-5,
            nominal: [0.0; N_STATES],
        };
        for i in 0..2000 {
            let t0 = f64::from(i) * 0.37;
            let k0 = integ.kinematics(t0);
            for dt in [0.01, 0.25, 0.5, 1.0] {
                let exact = integ.kinematics(t0 + dt);
                let near = integ.kinematics_near(&k0, profile.azimuth(t0), t0 + dt);
                assert!(
                    (exact.sin_azimuth - near.sin_azimuth).abs() < 4e-16,
                    "t0 {t0} dt {dt}"
                );
                assert!(
                    (exact.cos_azimuth - near.cos_azimuth).abs() < 4e-16,
                    "t0 {t0} dt {dt}"
                );
                assert_eq!(exact.vertical_rate, near.vertical_rate);
            }
        }
    }

    #[test]
    fn settings_are_checked() {
        let s = EvalSettings {
            estimated: vec![State::PhiX, State::KX],
            ..EvalSettings::default()
        };
        assert!(matches!(
            Evaluator::new(&s),
            Err(SweepError::InvalidStateSet { .. })
        ));
        let mut s = EvalSettings::default();
        s.prior_sigma[4] = 0.0;
        assert!(
            matches!(Evaluator::new(&s), Err(SweepError::InvalidValue { key, .. }) if key == "settings.prior_sigma.k_y")
        );
        let s = EvalSettings {
            noise_sigma: f64::NAN,
            ..EvalSettings::default()
        };
        assert!(Evaluator::new(&s).is_err());
        let ev = Evaluator::new(&EvalSettings::default()).unwrap();
        assert!(matches!(
            ev.evaluate(
                &mut Workspace::default(),
                &RotationProfile::scheme_ii(),
                0.5
            ),
            Err(SweepError::NotEnoughData { .. })
        ));
    }
}
