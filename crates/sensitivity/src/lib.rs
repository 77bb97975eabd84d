//! # alignlab-sensitivity
//!
//! Integration of the misalignment state together with its sensitivities (Eqs. 22-26).
//!
//! This first module, [`propagation`], is the shared integrator: classic fourth-order
//! Runge-Kutta applied to the misalignment dynamics f(X, t) of Eqs. 9, 10, 12 with the state
//! carried as forward-mode dual numbers. Differentiating the RK4 step is the same as applying
//! RK4 to the augmented system of state and trajectory sensitivity
//!
//! $$ \dot x = f(x, a, t), \qquad
//!    \dot\Lambda = \frac{\partial f}{\partial x}\Lambda + \frac{\partial f}{\partial a},
//!    \quad \Lambda(0) = 0 \quad (23, 26) $$
//!
//! (the derivative of each RK4 stage is the RK4 stage of the variational equation), so the
//! sensitivities are those of Eq. 26, integrated alongside the state with the same step.

pub mod propagation;

pub use propagation::{StepSensitivity, propagate_step, rk4_step};
