//! The bound of the design's target under process noise (bias instability) and its exact
//! gradient.
//!
//! # The bound
//! When noise drives the states (a Gauss-Markov bias b with $\dot b = -b/\tau + w$), the
//! information about X(0) no longer bounds the error at T. The bound is then the posterior
//! covariance of the Kalman filter linearised along the nominal trajectory, the filter
//! crate's `InformationAnalysis::posterior`, here in fixed-size arithmetic:
//!
//! $$ P_k^- = \bar F_k P_{k-1}\bar F_k^T + Q, \qquad
//!    K_k = P_k^-H_k^T S_k^{-1},\ S_k = H_kP_k^-H_k^T + R, \qquad
//!    P_k = (I - K_kH_k)P_k^-(I - K_kH_k)^T + K_kRK_k^T \quad (R1) $$
//!
//! from $P_0$ = the prior on the estimated states (0 on the held ones), with $\bar F_k$ the
//! identity whose dynamic rows are the step Jacobian $F_k = \partial X_D(t_k)/\partial
//! X(t_{k-1})$ (the RK4 of the state and its sensitivity, restarted at $[I \mid 0]$ every
//! sample), $H_k = \partial h/\partial X$ at the nominal state, $Q$ the gyro noise's
//! discrete variances (Eqs. N3, N4) on the estimated states, and the bound of the target
//! τ = cᵀX(T)
//!
//! $$ \varphi = \sqrt{c^TP_Nc} \quad (R1') $$
//!
//! ($\sqrt{(P_N)_{\varphi_y\varphi_y}}$ for φy, computed as that entry).
//!
//! # The adjoint of the recursion
//! With $\Lambda = \partial\varphi^2/\partial P$ (symmetric), starting from
//! $\Lambda_N = cc^T$ ($e_{\varphi_y}e_{\varphi_y}^T$ for φy), the derivative of (R1) gives, backwards over
//! the samples (it holds for the Joseph form because it equals the standard form
//! $P = P^- - P^-H^TS^{-1}HP^-$ as a function):
//!
//! $$ \Theta_k = \frac{\partial\varphi^2}{\partial H_k} = -2K_k^T\Lambda_kP_k, \quad
//!    \Lambda_k^- = (I - K_kH_k)^T\Lambda_k(I - K_kH_k), \quad
//!    \Gamma_k = \frac{\partial\varphi^2}{\partial\bar F_k} = 2\Lambda_k^-\bar F_kP_{k-1},
//!    \quad \Lambda_{k-1} = \bar F_k^T\Lambda_k^-\bar F_k \quad (R2) $$
//!
//! so that $d\varphi^2 = \sum_k \mathrm{tr}(\Gamma_k^T dF_k) + \mathrm{tr}(\Theta_k^T dH_k)$
//! (Q does not depend on the profile). What is left is the derivative of the scalar
//! functionals $\mathrm{tr}(\Gamma_k^TF_k)$ and $\mathrm{tr}(\Theta_k^TH_k)$ with respect to
//! the kinematics, through the nominal trajectory as well as directly.
//!
//! # The adjoint of the linearisation
//! Over sample interval k the integrated system is $w = (x, Y)$, $Y = \partial
//! X_D/\partial X(t_{k-1})$ on the active columns, with $\dot x = f$,
//! $\dot Y = J_A(x, \kappa)\[Y; E\]$ ($E$ the unit rows of the constant active states) and
//! $F_k = Y(t_k)$. A reverse sweep of the discrete RK4 steps (as (D4), the exact
//! derivative of the arithmetic done) carries the cotangent $(\lambda_x, \Lambda_Y)$
//! backwards: $\Lambda_Y(t_k) = \Gamma_k$ on the active columns, and at each sample
//! $\lambda_x$ gains $\partial\,\mathrm{tr}(\Theta_k^TH_k)/\partial x_k$. Through a stage with
//! cotangent $(a_x, A_Y)$,
//!
//! $$ b_x = f_x^Ta_x + \frac{\partial}{\partial x}\sum_r J_A\[r,:\]\,u_r, \quad
//!    B_Y = J_D^TA_Y, \quad
//!    b_\kappa = f_\kappa^Ta_x + \frac{\partial}{\partial\kappa}\sum_r J_A\[r,:\]\,u_r, \qquad
//!    u_r = \[Y; E\]\,A_Y\[r,:\]^T \quad (R3) $$
//!
//! because $\mathrm{tr}(A_Y^TJ_A\[Y;E\]) = \sum_r J_A\[r,:\]u_r$: one directional derivative of
//! $f_r$ per dynamic row. One evaluation of the model's generic f in hyper-dual numbers gives
//! all of it: the first derivative part carries the $N_D$ directions $u_r$, the second the
//! $N_D + 2$ inputs $(x, A, V)$ (s and c seeded as functions of A, as in the white-noise
//! adjoint); $f_x$, $f_\kappa$ and $J_D$ are the second part, the mixed part
//! $\partial(J_A u_r)/\partial(x, \kappa)$. The output term is one evaluation of h with the
//! $N_Y$ directions $\Theta_k\[o,:\]$. Finally $\partial\varphi/\partial q =
//! (\partial\varphi^2/\partial q)/(2\varphi)$ through (D1).
//!
//! Cost: the forward recursion stores, per sample, $P_k$, $K_k$, $F_k$ and $H_k$ and the
//! step starts of the RK4; the reverse recursion is a few $N_X \times N_X$ products per
//! sample and one hyper-dual evaluation of f per RK4 stage — independent of the number of
//! knots.

use super::{DesignObjective, StepKinematics, rk4_step, stage_rates, step_times};
use crate::error::DesignError;
use crate::knots::KnotGradient;
use alignlab_model::{AlignmentModel, Augmented, Kinematics, Propagator, Turntable};
use nalgebra::{Const, SMatrix, SVector, U1};
use num_dual::{Derivative, HyperDualSVec64};

/// The recursion's constant data: the nominal point, which states are estimated, their prior
/// variances, the process variance per sample interval and R.
pub(super) struct RiccatiData<const NX: usize> {
    /// The nominal point the recursion is linearised about.
    pub nominal: [f64; NX],
    /// Prior variance per state (0 for the held ones).
    pub prior_variance: [f64; NX],
    /// Process variance per sampling interval per state (0 for the held ones).
    pub process_variance: [f64; NX],
    /// R = σ² per output.
    pub r: f64,
    /// Position of φy in the model's states.
    pub phi_y: usize,
    /// The target's weights c over the model's states, when it is not φy (None: φy, whose
    /// variance is read as the entry $P_{\varphi_y\varphi_y}$).
    pub target: Option<[f64; NX]>,
}

impl<const NX: usize> RiccatiData<NX> {
    /// The target's variance $c^TPc$ (R1').
    fn target_variance(&self, p: &SMatrix<f64, NX, NX>) -> f64 {
        match &self.target {
            None => p[(self.phi_y, self.phi_y)],
            Some(c) => {
                let c = SVector::<f64, NX>::from(*c);
                c.dot(&(p * c))
            }
        }
    }
}

/// What the forward recursion leaves for the reverse one.
pub(super) struct Tape<const NX: usize, const NY: usize, const ND: usize, const NA: usize> {
    /// $P_0 \dots P_N$.
    posterior: Vec<SMatrix<f64, NX, NX>>,
    /// $K_k$, $H_k$, $F_k$ (dynamic rows) per sample.
    gain: Vec<SMatrix<f64, NX, NY>>,
    output_jacobian: Vec<SMatrix<f64, NY, NX>>,
    step_jacobian: Vec<SMatrix<f64, ND, NX>>,
    /// The nominal dynamic states at every sample ($x_1 \dots x_N$).
    x: Vec<SVector<f64, ND>>,
    /// Per RK4 step: its start (x, Y), start time, length and kinematics.
    steps: Vec<(Augmented<ND, NA>, f64, f64, StepKinematics)>,
}

impl<const NX: usize, const NY: usize, const ND: usize, const NA: usize> Tape<NX, NY, ND, NA> {
    pub(super) fn with_capacity(samples: usize, steps: usize) -> Self {
        Self {
            posterior: Vec::with_capacity(samples + 1),
            gain: Vec::with_capacity(samples),
            output_jacobian: Vec::with_capacity(samples),
            step_jacobian: Vec::with_capacity(samples),
            x: Vec::with_capacity(samples),
            steps: Vec::with_capacity(steps),
        }
    }
}

/// $\bar FP\bar F^T$ with $\bar F$ the identity but for the dynamic rows `fd`: only the
/// dynamic rows and columns change ($4N_X^2N_D$ flops instead of $4N_X^3$).
fn propagate<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
    p: &SMatrix<f64, NX, NX>,
    fd: &SMatrix<f64, ND, NX>,
) -> SMatrix<f64, NX, NX>
where
    M: AlignmentModel<NX, NY, ND, NA>,
{
    // A = F̄P: the dynamic rows are F_D P.
    let fp = fd * p;
    let mut a = *p;
    for (r, &d) in M::DYNAMIC.iter().enumerate() {
        a.set_row(d, &fp.row(r));
    }
    // A F̄ᵀ: the dynamic columns are A F_Dᵀ.
    let afd = a * fd.transpose();
    for (r, &d) in M::DYNAMIC.iter().enumerate() {
        a.set_column(d, &afd.column(r));
    }
    a
}

impl DesignObjective {
    /// (R1) over `samples` samples: $c^TP_Nc$ (R1'), with the tape for the
    /// reverse sweep when `tape` is given.
    pub(super) fn riccati_forward<
        M,
        const NX: usize,
        const NY: usize,
        const ND: usize,
        const NA: usize,
    >(
        &self,
        model: &M,
        data: &RiccatiData<NX>,
        samples: usize,
        mut tape: Option<&mut Tape<NX, NY, ND, NA>>,
        on_sample: &mut dyn FnMut(usize, f64),
    ) -> Result<f64, DesignError>
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        let nominal = data.nominal;
        let p = Propagator::new(model, &nominal, self.midpoint);
        let tt: Turntable<'_> = model.turntable();
        let mut kin = tt.at(0.0);
        let mut x: SVector<f64, ND> = SVector::from_fn(|i, _| nominal[M::DYNAMIC[i]]);
        let mut cov = SMatrix::<f64, NX, NX>::from_diagonal(&SVector::from(data.prior_variance));
        if let Some(t) = tape.as_deref_mut() {
            t.posterior.push(cov);
        }
        let (dt, m) = (self.settings.sample_interval_s, self.settings.substeps);
        for k in 1..=samples {
            let (t_prev, t_next) = ((k - 1) as f64 * dt, k as f64 * dt);
            let mut z = Augmented::<ND, NA>::initial(x.into());
            for j in 0..m {
                let (t0, t1) = step_times(t_prev, t_next, j, m);
                let h = t1 - t0;
                let km = self.midpoint(&tt, &kin, t0, h);
                let k1 = tt.at(t1);
                if let Some(t) = tape.as_deref_mut() {
                    t.steps.push((z, t0, h, [kin, km, k1]));
                }
                rk4_step(&p, &mut z, [&kin, &km, &k1], h);
                kin = k1;
            }
            x = z.x;
            let fd = Propagator::<M, NX, NY, ND, NA>::state_sensitivity(&z);
            let hk = model.output_jacobian(&p.full(&z), &kin);
            // Time update: only the dynamic rows of F̄ differ from the identity.
            cov = propagate::<M, NX, NY, ND, NA>(&cov, &fd);
            for i in 0..NX {
                cov[(i, i)] += data.process_variance[i];
            }
            // Measurement update, Joseph form as two rank-N_Y corrections (the filter's).
            let ph = cov * hk.transpose();
            let mut s = hk * ph;
            for i in 0..NY {
                s[(i, i)] += data.r;
            }
            let s_inv = s.try_inverse().ok_or(DesignError::NonFinite {
                what: "innovation covariance of the bound",
            })?;
            let gain = ph * s_inv;
            let p1 = cov - gain * ph.transpose();
            let p2 = p1 - (p1 * hk.transpose()) * gain.transpose();
            cov = p2 + (gain * gain.transpose()) * data.r;
            cov = 0.5 * (cov + cov.transpose());
            on_sample(k, data.target_variance(&cov));
            if let Some(t) = tape.as_deref_mut() {
                t.posterior.push(cov);
                t.gain.push(gain);
                t.output_jacobian.push(hk);
                t.step_jacobian.push(fd);
                t.x.push(x);
            }
        }
        let v = data.target_variance(&cov);
        if !(v.is_finite() && v > 0.0 && x.iter().all(|v| v.is_finite())) {
            return Err(DesignError::NonFinite {
                what: "Riccati recursion of the bound",
            });
        }
        Ok(v)
    }

    /// ∂φ²/∂q of (R1) by (R2)-(R3), from the forward recursion's tape.
    pub(super) fn riccati_reverse<
        M,
        const NX: usize,
        const NY: usize,
        const ND: usize,
        const NA: usize,
        const P: usize,
    >(
        &self,
        model: &M,
        data: &RiccatiData<NX>,
        tape: &Tape<NX, NY, ND, NA>,
    ) -> Vec<f64>
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        debug_assert!(ND + 2 <= P);
        let nominal = data.nominal;
        let p = Propagator::new(model, &nominal, self.midpoint);
        let samples = tape.gain.len();
        let (dt, m) = (self.settings.sample_interval_s, self.settings.substeps);
        let mut lam = SMatrix::<f64, NX, NX>::zeros();
        match &data.target {
            None => lam[(data.phi_y, data.phi_y)] = 1.0,
            Some(c) => {
                let c = SVector::<f64, NX>::from(*c);
                lam = c * c.transpose();
            }
        }
        let mut lx = SVector::<f64, ND>::zeros();
        let mut kg = KnotGradient::new(self.grid);
        for k in (1..=samples).rev() {
            let (pk, gain, hk) = (
                &tape.posterior[k],
                &tape.gain[k - 1],
                &tape.output_jacobian[k - 1],
            );
            // (R2), measurement update.
            // Λ⁻ as the product with I − KH, not expanded into Λ − HᵀKᵀΛ − ΛKH + …: the
            // expansion cancels large terms (it lost 3 digits of Λ⁻ in a test).
            let theta: SMatrix<f64, NY, NX> = (gain.transpose() * lam) * pk * -2.0;
            let ikh = SMatrix::<f64, NX, NX>::identity() - gain * hk;
            let lam_minus = ikh.transpose() * lam * ikh;
            // (R2), time update, with F̄ the identity but for its dynamic rows F_D:
            // Λ⁻F̄ = Λ⁻Z + Λ⁻[:, D]F_D and F̄ᵀ(Λ⁻F̄) = Z(Λ⁻F̄) + F_Dᵀ(Λ⁻F̄)[D, :] (Z the
            // identity without the dynamic entries); Γ's dynamic rows are 2(Λ⁻F̄)[D, :]P.
            let fd = &tape.step_jacobian[k - 1];
            let lam_d = SMatrix::<f64, NX, ND>::from_fn(|i, r| lam_minus[(i, M::DYNAMIC[r])]);
            let mut lf = lam_minus;
            for &d in &M::DYNAMIC {
                lf.column_mut(d).fill(0.0);
            }
            lf += lam_d * fd;
            let lf_d = SMatrix::<f64, ND, NX>::from_fn(|r, j| lf[(M::DYNAMIC[r], j)]);
            let gamma_d = (lf_d * tape.posterior[k - 1]) * 2.0;
            lam = lf;
            for &d in &M::DYNAMIC {
                lam.row_mut(d).fill(0.0);
            }
            lam += fd.transpose() * lf_d;
            // The output term at t_k: ∂ tr(Θ^T H)/∂(x_k, κ_k).
            let t_k = k as f64 * dt;
            let last = &tape.steps[k * m - 1].3[2];
            let (cx, ckin) =
                output_term::<M, NX, NY, ND, NA, P>(&nominal, &tape.x[k - 1], last, model, &theta);
            lx += cx;
            kg.add(t_k, ckin[0], ckin[1]);
            // Λ_Y(t_k) = Γ on the dynamic rows and active columns.
            let mut ly = SMatrix::<f64, ND, NA>::from_fn(|r, c| gamma_d[(r, M::ACTIVE[c])]);
            for (z0, t0, h, kins) in tape.steps[(k - 1) * m..k * m].iter().rev() {
                reverse_step::<M, NX, NY, ND, NA, P>(
                    &p, &nominal, z0, *t0, *h, kins, &mut lx, &mut ly, &mut kg,
                );
            }
            // Y restarts at [I | 0] at t_{k-1}: its cotangent ends here; λ_x flows on.
        }
        kg.finish()
    }
}

type Hd<const M: usize, const P: usize> = HyperDualSVec64<M, P>;

fn unit2<const P: usize>(i: usize, d: f64) -> Derivative<f64, U1, Const<P>> {
    let mut v = SMatrix::<f64, 1, P>::zeros();
    v[i] = d;
    Derivative::some(v)
}

/// s, c and V as functions of the inputs A (ds/dA = c, dc/dA = −s) and V, at input
/// positions ND and ND + 1 of the second derivative part.
fn lift_kinematics<const M: usize, const P: usize>(
    k: &Kinematics,
    nd: usize,
) -> Kinematics<Hd<M, P>> {
    let var = |re: f64, d: f64, i: usize| {
        Hd::<M, P>::new(re, Derivative::none(), unit2::<P>(i, d), Derivative::none())
    };
    Kinematics {
        sin_azimuth: var(k.sin_azimuth, k.cos_azimuth, nd),
        cos_azimuth: var(k.cos_azimuth, -k.sin_azimuth, nd),
        horizontal_earth_rate: Hd::<M, P>::from_re(k.horizontal_earth_rate),
        vertical_rate: var(k.vertical_rate, 1.0, nd + 1),
    }
}

/// $\partial\,\mathrm{tr}(\Theta^TH(x, \kappa))/\partial(x, A, V)$ at one sample: h in
/// hyper-duals whose first part carries the $N_Y$ directions $\Theta[o,:]$.
fn output_term<
    M,
    const NX: usize,
    const NY: usize,
    const ND: usize,
    const NA: usize,
    const P: usize,
>(
    nominal: &[f64; NX],
    x: &SVector<f64, ND>,
    kin: &Kinematics,
    model: &M,
    theta: &SMatrix<f64, NY, NX>,
) -> (SVector<f64, ND>, [f64; 2])
where
    M: AlignmentModel<NX, NY, ND, NA>,
{
    let mut state: [Hd<NY, P>; NX] = std::array::from_fn(|c| {
        Hd::<NY, P>::new(
            nominal[c],
            Derivative::some(theta.column(c).into_owned()),
            Derivative::none(),
            Derivative::none(),
        )
    });
    for (i, &p) in M::DYNAMIC.iter().enumerate() {
        state[p].re = x[i];
        state[p].eps2 = unit2::<P>(i, 1.0);
    }
    let h = model.outputs_at(&state, &lift_kinematics::<NY, P>(kin, ND));
    let mut cx = SVector::<f64, ND>::zeros();
    let mut ck = [0.0; 2];
    for (o, d) in h.iter().enumerate() {
        let e12 = d.eps1eps2.unwrap_generic(Const::<NY>, Const::<P>);
        for (i, c) in cx.iter_mut().enumerate() {
            *c += e12[(o, i)];
        }
        for (i, c) in ck.iter_mut().enumerate() {
            *c += e12[(o, ND + i)];
        }
    }
    (cx, ck)
}

/// The cotangent of one stage's (x, Y) and of its kinematics (∂/∂A, ∂/∂V) from the
/// cotangent $(a_x, A_Y)$ of its rates (R3).
fn stage_vjp<
    M,
    const NX: usize,
    const NY: usize,
    const ND: usize,
    const NA: usize,
    const P: usize,
>(
    model: &M,
    nominal: &[f64; NX],
    w: &Augmented<ND, NA>,
    kin: &Kinematics,
    ax: &SVector<f64, ND>,
    ay: &SMatrix<f64, ND, NA>,
) -> (SVector<f64, ND>, SMatrix<f64, ND, NA>, [f64; 2])
where
    M: AlignmentModel<NX, NY, ND, NA>,
{
    // u_r over the active states: (Y A_Yᵀ)[q, r] on the dynamic ones, A_Y[r, q] on the
    // constant ones.
    let ya = w.s * ay.transpose(); // ND × ND: [q, r]
    let mut state: [Hd<ND, P>; NX] = std::array::from_fn(|c| Hd::<ND, P>::from_re(nominal[c]));
    for (q, &pos) in M::ACTIVE.iter().enumerate() {
        let dir: SVector<f64, ND> = if q < ND {
            ya.row(q).transpose()
        } else {
            ay.column(q).into_owned()
        };
        state[pos].eps1 = Derivative::some(dir);
    }
    for (i, &pos) in M::DYNAMIC.iter().enumerate() {
        state[pos].re = w.x[i];
        state[pos].eps2 = unit2::<P>(i, 1.0);
    }
    let f = model.rates_at(&state, &lift_kinematics::<ND, P>(kin, ND));
    let mut bx = SVector::<f64, ND>::zeros();
    let mut bk = [0.0; 2];
    let mut jd = SMatrix::<f64, ND, ND>::zeros();
    for (r, d) in f.iter().enumerate() {
        let e2 = d.eps2.unwrap_generic(U1, Const::<P>);
        let e12 = d.eps1eps2.unwrap_generic(Const::<ND>, Const::<P>);
        for c in 0..ND {
            bx[c] += e2[c] * ax[r] + e12[(r, c)];
            jd[(r, c)] = e2[c];
        }
        for (i, b) in bk.iter_mut().enumerate() {
            *b += e2[ND + i] * ax[r] + e12[(r, ND + i)];
        }
    }
    (bx, jd.transpose() * ay, bk)
}

/// The reverse of one RK4 step of w = (x, Y) (as (D4)), from its start `z0`.
#[allow(clippy::too_many_arguments)]
fn reverse_step<
    M,
    const NX: usize,
    const NY: usize,
    const ND: usize,
    const NA: usize,
    const P: usize,
>(
    p: &Propagator<'_, M, NX, NY, ND, NA>,
    nominal: &[f64; NX],
    z0: &Augmented<ND, NA>,
    t0: f64,
    h: f64,
    [k0, km, k1]: &StepKinematics,
    lx: &mut SVector<f64, ND>,
    ly: &mut SMatrix<f64, ND, NA>,
    kg: &mut KnotGradient,
) where
    M: AlignmentModel<NX, NY, ND, NA>,
{
    let model = p.model();
    // The stage inputs, as the forward step computed them.
    let axpy = |d: &Augmented<ND, NA>, a: f64| Augmented {
        x: z0.x + d.x * a,
        s: z0.s + d.s * a,
    };
    let w1 = *z0;
    let d1 = stage_rates(p, &w1, k0);
    let w2 = axpy(&d1, 0.5 * h);
    let d2 = stage_rates(p, &w2, km);
    let w3 = axpy(&d2, 0.5 * h);
    let d3 = stage_rates(p, &w3, km);
    let w4 = axpy(&d3, h);
    let stages = [(&w1, k0), (&w2, km), (&w3, km), (&w4, k1)];
    let mut a: [(SVector<f64, ND>, SMatrix<f64, ND, NA>); 4] = [
        (*lx * (h / 6.0), *ly * (h / 6.0)),
        (*lx * (h / 3.0), *ly * (h / 3.0)),
        (*lx * (h / 3.0), *ly * (h / 3.0)),
        (*lx * (h / 6.0), *ly * (h / 6.0)),
    ];
    let coef = [0.0, 0.5 * h, 0.5 * h, h];
    let mut mid = [0.0; 2];
    for i in (0..4).rev() {
        let (w, kin) = stages[i];
        let (bx, by, bk) =
            stage_vjp::<M, NX, NY, ND, NA, P>(model, nominal, w, kin, &a[i].0, &a[i].1);
        match i {
            3 => kg.add(t0 + h, bk[0], bk[1]),
            2 => mid = bk,
            1 => kg.add(t0 + 0.5 * h, mid[0] + bk[0], mid[1] + bk[1]),
            _ => kg.add(t0, bk[0], bk[1]),
        }
        *lx += bx;
        *ly += by;
        if i > 0 {
            a[i - 1].0 += bx * coef[i];
            a[i - 1].1 += by * coef[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alignlab_model::gauss_markov::{PrintedGaussMarkov, on_printed};
    use alignlab_model::{Midpoint, RotationProfile, Site};

    const NX: usize = on_printed::N_STATES;
    const ND: usize = on_printed::N_DYNAMIC;
    const NA: usize = on_printed::N_ACTIVE;

    /// (R3) against central differences of the contracted stage rates
    /// $a_x\cdot f + \mathrm{tr}(A_Y^TJ_A[Y;E])$ in x, Y, A and V, at a state of degrees
    /// (where the second-order terms are not small).
    #[test]
    fn stage_cotangent_matches_central_differences() {
        let site = Site::new(0.7).unwrap();
        let profile = RotationProfile::scheme_ii();
        let model = PrintedGaussMarkov::new(&site, &profile, 900.0);
        let nominal: [f64; NX] = std::array::from_fn(|i| 0.02 * (1.0 + i as f64).sin());
        let p = Propagator::new(&model, &nominal, Midpoint::Exact);
        let mut w = p.initial();
        for (i, v) in w.s.iter_mut().enumerate() {
            *v += 0.3 * (0.7 * i as f64).cos();
        }
        let ax = SVector::<f64, ND>::from_fn(|i, _| (1.3 * i as f64).sin() + 0.2);
        let ay = SMatrix::<f64, ND, NA>::from_fn(|r, c| ((r * NA + c) as f64 * 0.37).cos());
        let kin = model.turntable().at(37.0);
        let a0 = profile.azimuth(37.0);
        let contract = |w: &Augmented<ND, NA>, k: &Kinematics| {
            let d = stage_rates(&p, w, k);
            ax.dot(&d.x) + ay.component_mul(&d.s).sum()
        };
        let (bx, by, bk) = stage_vjp::<_, NX, { on_printed::N_OUTPUTS }, ND, NA, 8>(
            &model, &nominal, &w, &kin, &ax, &ay,
        );
        let h = 1e-6;
        let close = |ours: f64, fd: f64, what: &str| {
            assert!(
                (ours - fd).abs() <= 1e-6 * (1.0 + fd.abs()),
                "{what}: adjoint {ours:e}, central difference {fd:e}"
            );
        };
        for i in 0..ND {
            let (mut wp, mut wm) = (w, w);
            wp.x[i] += h;
            wm.x[i] -= h;
            close(
                bx[i],
                (contract(&wp, &kin) - contract(&wm, &kin)) / (2.0 * h),
                "x",
            );
        }
        for (i, ours) in by.iter().enumerate() {
            let (mut wp, mut wm) = (w, w);
            wp.s[i] += h;
            wm.s[i] -= h;
            close(
                *ours,
                (contract(&wp, &kin) - contract(&wm, &kin)) / (2.0 * h),
                "Y",
            );
        }
        let with_azimuth = |a: f64| Kinematics {
            sin_azimuth: a.sin(),
            cos_azimuth: a.cos(),
            ..kin
        };
        let fd_a =
            (contract(&w, &with_azimuth(a0 + h)) - contract(&w, &with_azimuth(a0 - h))) / (2.0 * h);
        close(bk[0], fd_a, "A");
        let with_v = |dv: f64| Kinematics {
            vertical_rate: kin.vertical_rate + dv,
            ..kin
        };
        let fd_v = (contract(&w, &with_v(h)) - contract(&w, &with_v(-h))) / (2.0 * h);
        close(bk[1], fd_v, "V");
    }
}
