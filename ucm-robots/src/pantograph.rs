//! The pantograph plant: closed-chain five-bar dynamics in the two actuated coordinates.
//!
//! This model is deliberately independent of the controller's kinematics
//! (`ucm_kinematics::Pantograph`): it has its own closed-form geometry, so that a bug in one
//! does not hide in the other.
//!
//! # Geometry
//!
//! Base joints at $A_1 = (-h/2, 0)$, $A_2 = (h/2, 0)$ (m); proximal links of length $l_1$ at
//! absolute angles $q_1$, $q_2$ (rad, counter-clockwise from $+x$) end at the elbows
//! $E_i = A_i + l_1 (\cos q_i, \sin q_i)$; distal links of length $l_2$ at absolute angles
//! $\theta_i$ (the passive angles) meet at the end effector $P$, taken on the left of
//! $E_1 \to E_2$ (the $+y$ side when the elbows are side by side).
//!
//! # Dynamics
//!
//! Every body $b$ (two proximal links, two distal links, an end-effector point mass, two
//! reflected rotors) has a CoM velocity $v_b = J_{v,b}(q)\dot q$ and an angular velocity
//! $\omega_b = J_{\omega,b}(q)\dot q$ obtained from the loop closure: with $u_i$ the unit
//! vector of distal link $i$ and $n_i$ its normal, $u_i \cdot \dot P = u_i \cdot \dot E_i$
//! gives $\dot P = J \dot q$, and $\dot\theta_i = n_i \cdot (\dot P - \dot E_i)/l_2$. Since $q$ are
//! independent coordinates of the closed chain, Lagrange's equations are
//!
//! $$M(q)\ddot q + h(q, \dot q) = \tau - \tau_f(\dot q) - J^T F_e + \tau_g(q),$$
//!
//! $$M = \sum_b m_b J_{v,b}^T J_{v,b} + I_b J_{\omega,b}^T J_{\omega,b}, \qquad
//! h = \sum_b m_b J_{v,b}^T a_b^0 + I_b J_{\omega,b}^T \alpha_b^0,$$
//!
//! where $a_b^0$, $\alpha_b^0$ are the CoM and angular accelerations at $\ddot q = 0$ (the
//! velocity-product terms), computed **exactly** from the second derivative of the loop
//! closure: $u_i \cdot \ddot P^0 = u_i \cdot \ddot E_i^0 - l_2 \dot\theta_i^2$,
//! $\ddot E_i^0 = -l_1 \dot q_i^2 (\cos q_i, \sin q_i)$,
//! $\ddot\theta_i^0 = n_i \cdot (\ddot P^0 - \ddot E_i^0)/l_2$. (Planar bodies have no
//! gyroscopic term.) The test `energy_is_conserved` checks the result: the unforced,
//! frictionless plant keeps its kinetic energy to better than $10^{-6}$ over 1 s.
//!
//! # Actuators
//!
//! Faulhaber 3242G012-BX4 with a 1:19 gearhead (the paper, §III), in current (torque) mode.
//! See [`MotorData::faulhaber_3242g012bx4`] for the figures and their sources.

use crate::math::{Mat2, Vec2, dot, solve2};

/// Motor and gearhead data, referred to the joint (output shaft) unless stated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorData {
    /// Rotor inertia `J_r`, kg·m² (at the motor shaft).
    pub rotor_inertia: f64,
    /// Gear ratio `N` (motor turns per output turn). Default 19.
    pub gear_ratio: f64,
    /// Gearhead efficiency η (output torque = η N × motor torque in the limit figures).
    pub gear_efficiency: f64,
    /// Torque constant `k_M`, N·m/A (motor shaft).
    pub torque_constant: f64,
    /// Continuous (thermal) motor torque, N·m (motor shaft).
    pub continuous_torque: f64,
    /// Peak motor torque the drive allows for short periods, N·m (motor shaft).
    pub peak_torque: f64,
    /// Coulomb friction at the output (motor static friction × N plus gearhead), N·m.
    pub coulomb_friction: f64,
    /// Viscous friction at the output (motor dynamic friction × N² plus gearhead),
    /// N·m·s/rad.
    pub viscous_friction: f64,
    /// Velocity scale of the smooth Coulomb term `f_c tanh(q̇ / v_s)`, rad/s. It must be large
    /// enough for the substep integrator: `f_c / (v_s M) · Δt_sub ≪ 1`. Default 1e-3 rad/s.
    pub friction_smoothing: f64,
}

impl MotorData {
    /// The paper's drive: Faulhaber 3242G012-BX4 brushless DC servomotor with a 1:19
    /// gearhead.
    ///
    /// **Sources.** The paper gives the motor type, the 1:19 ratio and the encoder. The
    /// 3242 BX4 data sheet itself could not be found in the searchable corpus; the figures
    /// below are therefore **plausible values, not data-sheet figures**, chosen between two
    /// neighbouring Faulhaber data sheets that were found:
    ///
    /// * Faulhaber 2232 … BX4 (22 mm × 32 mm; manual "2232 BX4 S series", §7.2 operating
    ///   data): rotor inertia 4.2–5.2 g·cm², static friction 0.6–0.85 mN·m, dynamic friction
    ///   5.5e-5–1.5e-4 mN·m/rpm, torque up to 7–13 mN·m continuous;
    /// * Faulhaber 3564 K 012 B (35 mm × 64 mm): rotor inertia 34 g·cm², static friction
    ///   1.10 mN·m, dynamic friction 2.4e-4 mN·m/rpm, continuous torque 47.1 mN·m, torque
    ///   constant 14.5 mN·m/A.
    ///
    /// Used here (3242: 32 mm × 42 mm, 4-pole): `J_r` = 24 g·cm², `k_M` = 18.5 mN·m/A,
    /// continuous torque 56 mN·m (the value in Faulhaber's product overview for the 3242 BX4,
    /// from memory, unverified), peak torque 2 × continuous (drive current limit, typical for
    /// the MCBL 3006 S driver of the paper; unverified), static friction 1.0 mN·m, dynamic
    /// friction 2.0e-4 mN·m/rpm; gearhead efficiency 0.8 (two-stage planetary, plausible) and
    /// gearhead no-load friction 0.01 N·m at the output (plausible).
    ///
    /// Referred to the output: reflected inertia `J_r N²` = 8.66e-4 kg·m², Coulomb friction
    /// 1.0e-3 × 19 + 0.01 = 0.029 N·m, viscous friction 2.0e-7 N·m/rpm × 60/2π × 19² =
    /// 6.9e-4 N·m·s/rad.
    pub fn faulhaber_3242g012bx4() -> Self {
        let n = 19.0;
        let rpm_to_rad_s = 2.0 * core::f64::consts::PI / 60.0;
        Self {
            rotor_inertia: 24e-7,
            gear_ratio: n,
            gear_efficiency: 0.8,
            torque_constant: 18.5e-3,
            continuous_torque: 56e-3,
            peak_torque: 112e-3,
            coulomb_friction: 1.0e-3 * n + 0.01,
            viscous_friction: 2.0e-7 / rpm_to_rad_s * n * n,
            friction_smoothing: 1e-3,
        }
    }

    /// Reflected rotor inertia at the output, `J_r N²`, kg·m².
    #[inline]
    pub fn reflected_inertia(&self) -> f64 {
        self.rotor_inertia * self.gear_ratio * self.gear_ratio
    }

    /// Continuous torque at the output, `η N T_cont`, N·m.
    pub fn continuous_output_torque(&self) -> f64 {
        self.gear_efficiency * self.gear_ratio * self.continuous_torque
    }

    /// Peak torque at the output, `η N T_peak`, N·m.
    pub fn peak_output_torque(&self) -> f64 {
        self.gear_efficiency * self.gear_ratio * self.peak_torque
    }

    /// Friction torque at the output at joint velocity `qd` (rad/s), N·m: smooth Coulomb
    /// plus viscous, opposing the motion when subtracted from the drive torque.
    #[inline]
    pub fn friction(&self, qd: f64) -> f64 {
        self.coulomb_friction * (qd / self.friction_smoothing).tanh() + self.viscous_friction * qd
    }
}

/// Mass properties of one link (a slender bar) or of the end-effector point mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkData {
    /// Mass, kg.
    pub mass: f64,
    /// Distance of the CoM from the proximal joint along the link, m.
    pub com: f64,
    /// Moment of inertia about the CoM (axis normal to the plane), kg·m².
    pub inertia: f64,
}

impl LinkData {
    /// A uniform bar of aluminium (ρ = 2700 kg/m³) of length `l` and cross-section `w × t`
    /// (m): CoM at `l/2`, `I = m l²/12` (slender bar; the `w²` term is below 1 %).
    pub fn aluminium_bar(l: f64, w: f64, t: f64) -> Self {
        let mass = 2700.0 * l * w * t;
        Self {
            mass,
            com: l / 2.0,
            inertia: mass * (l * l + w * w) / 12.0,
        }
    }
}

/// Parameters of the pantograph plant. Defaults: [`PlantParams::paper`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantParams {
    /// Base length `h`, m. Default 0.09 (paper).
    pub h: f64,
    /// Proximal link length `l1`, m. Default 0.15 (paper).
    pub l1: f64,
    /// Distal link length `l2`, m. Default 0.20 (paper).
    pub l2: f64,
    /// Proximal links (both). Default: aluminium bar 0.15 × 0.015 × 0.006 m (36 g).
    pub proximal: LinkData,
    /// Distal links (both). Default: aluminium bar 0.20 × 0.015 × 0.006 m (49 g).
    pub distal: LinkData,
    /// End-effector point mass at `P` (joint pin, bearings, probe), kg. Default 0.03.
    pub end_mass: f64,
    /// Motor and gearhead (both joints). Default [`MotorData::faulhaber_3242g012bx4`].
    pub motor: MotorData,
    /// Gravity in the task plane, m/s². Default `[0, 0]`: the pantograph of the paper moves in
    /// a horizontal plane.
    pub gravity: [f64; 2],
}

impl PlantParams {
    /// The paper's pantograph with the stated links and motors.
    pub fn paper() -> Self {
        Self {
            h: 0.09,
            l1: 0.15,
            l2: 0.20,
            proximal: LinkData::aluminium_bar(0.15, 0.015, 0.006),
            distal: LinkData::aluminium_bar(0.20, 0.015, 0.006),
            end_mass: 0.03,
            motor: MotorData::faulhaber_3242g012bx4(),
            gravity: [0.0, 0.0],
        }
    }
}

impl Default for PlantParams {
    fn default() -> Self {
        Self::paper()
    }
}

/// The closed chain cannot be assembled at this configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AssemblyFault {
    /// The elbows are farther apart than `2 l2` or coincide, or `q` is not finite.
    NotAssemblable,
    /// The distal links are aligned (type-2 singularity).
    Singular,
}

/// Everything kinematic at one configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geometry {
    /// End effector `P`, m.
    pub p: Vec2,
    /// Elbows `E_i`, m.
    pub e: [Vec2; 2],
    /// `J = ∂P/∂q`, m/rad.
    pub jac: Mat2,
    /// `∂θ/∂q`, rad/rad.
    pub theta_jac: Mat2,
    /// `(cos q_i, sin q_i)`.
    pub cq: [Vec2; 2],
    /// Unit vectors of the distal links, `(cos θ_i, sin θ_i)`.
    pub u: [Vec2; 2],
}

impl Geometry {
    /// Passive (distal) absolute angles `θ_i`, rad, in `(−π, π]`.
    pub fn theta(&self) -> [f64; 2] {
        self.u.map(|u| u[1].atan2(u[0]))
    }
}

/// The pantograph plant model (immutable); [`PlantState`] holds `q`, `q̇`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PantographPlant {
    /// Parameters.
    pub params: PlantParams,
}

/// Joint state of the plant.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PlantState {
    /// Joint angles `q`, rad.
    pub q: [f64; 2],
    /// Joint velocities `q̇`, rad/s.
    pub qd: [f64; 2],
}

fn unit(a: f64) -> Vec2 {
    [a.cos(), a.sin()]
}

fn rot90(v: Vec2) -> Vec2 {
    [-v[1], v[0]]
}

impl PantographPlant {
    /// A plant with the given parameters.
    pub fn new(params: PlantParams) -> Self {
        Self { params }
    }

    /// Forward geometry at `q`.
    #[inline(always)]
    pub fn geometry(&self, q: [f64; 2]) -> Result<Geometry, AssemblyFault> {
        let p = &self.params;
        if !(q[0].is_finite() && q[1].is_finite()) {
            return Err(AssemblyFault::NotAssemblable);
        }
        let a = [[-p.h / 2.0, 0.0], [p.h / 2.0, 0.0]];
        let cq = q.map(unit);
        let e = [0, 1].map(|i| [a[i][0] + p.l1 * cq[i][0], a[i][1] + p.l1 * cq[i][1]]);
        let d = [e[1][0] - e[0][0], e[1][1] - e[0][1]];
        let dist = (d[0] * d[0] + d[1] * d[1]).sqrt();
        let half = dist / 2.0;
        if !(dist > 1e-9 && half < p.l2) {
            return Err(AssemblyFault::NotAssemblable);
        }
        let height = (p.l2 * p.l2 - half * half).sqrt();
        let nrm = [-d[1] / dist, d[0] / dist];
        let pos = [
            (e[0][0] + e[1][0]) / 2.0 + nrm[0] * height,
            (e[0][1] + e[1][1]) / 2.0 + nrm[1] * height,
        ];
        let u = [0, 1].map(|i| [(pos[0] - e[i][0]) / p.l2, (pos[1] - e[i][1]) / p.l2]);
        let n = u.map(rot90);
        let pq = cq.map(rot90);
        // u_i · Ṗ = u_i · Ė_i = l1 (u_i · perp(q_i)) q̇_i.
        let umat = [[u[0][0], u[0][1]], [u[1][0], u[1][1]]];
        let det = umat[0][0] * umat[1][1] - umat[0][1] * umat[1][0];
        if det.abs() < 1e-9 {
            return Err(AssemblyFault::Singular);
        }
        let b = [0, 1].map(|i| p.l1 * dot(u[i], pq[i]));
        let mut jac = [[0.0; 2]; 2];
        for c in 0..2 {
            let mut rhs = [0.0; 2];
            rhs[c] = b[c];
            let col = solve2(umat, rhs);
            jac[0][c] = col[0];
            jac[1][c] = col[1];
        }
        // θ̇_i = n_i · (Ṗ − Ė_i) / l2.
        let mut theta_jac = [[0.0; 2]; 2];
        for i in 0..2 {
            for c in 0..2 {
                let mut v = [jac[0][c], jac[1][c]];
                if c == i {
                    v[0] -= p.l1 * pq[i][0];
                    v[1] -= p.l1 * pq[i][1];
                }
                theta_jac[i][c] = dot(n[i], v) / p.l2;
            }
        }
        Ok(Geometry {
            p: pos,
            e,
            jac,
            theta_jac,
            cq,
            u,
        })
    }

    /// Inverse kinematics (elbows out, the mode of the forward solution): `q` with `P(q) = p`.
    pub fn inverse(&self, target: [f64; 2]) -> Option<[f64; 2]> {
        let p = &self.params;
        let a = [[-p.h / 2.0, 0.0], [p.h / 2.0, 0.0]];
        let mut q = [0.0; 2];
        for i in 0..2 {
            let w = [target[0] - a[i][0], target[1] - a[i][1]];
            let dist = (w[0] * w[0] + w[1] * w[1]).sqrt();
            let c = (p.l1 * p.l1 + dist * dist - p.l2 * p.l2) / (2.0 * p.l1 * dist);
            if c.is_nan() || c.abs() > 1.0 {
                return None;
            }
            let phi = w[1].atan2(w[0]);
            q[i] = if i == 0 {
                phi + c.acos()
            } else {
                phi - c.acos()
            };
        }
        let g = self.geometry(q).ok()?;
        let err = ((g.p[0] - target[0]).powi(2) + (g.p[1] - target[1]).powi(2)).sqrt();
        (err < 1e-9).then_some(q)
    }

    /// The body Jacobians: for each of the five moving bodies (proximal 1, 2, distal 1, 2,
    /// end mass), the CoM velocity Jacobian (m/rad) and angular velocity row (rad/rad). The
    /// straightforward formulation, kept as the tests' reference of the fused evaluation
    /// ([`Self::body_jacobians`] with `mass_matrix_from`, `bias_from`, `gravity_from`).
    #[cfg(test)]
    fn bodies(&self, g: &Geometry) -> [(LinkData, Mat2, [f64; 2]); 5] {
        let p = &self.params;
        let prox = |i: usize| {
            let d = rot90(g.cq[i]);
            let mut jv = [[0.0; 2]; 2];
            jv[0][i] = p.proximal.com * d[0];
            jv[1][i] = p.proximal.com * d[1];
            let mut jw = [0.0; 2];
            jw[i] = 1.0;
            (p.proximal, jv, jw)
        };
        let dist = |i: usize| {
            let de = rot90(g.cq[i]);
            let dn = rot90(g.u[i]);
            let mut jv = [[0.0; 2]; 2];
            for c in 0..2 {
                let own = if c == i { p.l1 } else { 0.0 };
                jv[0][c] = own * de[0] + p.distal.com * dn[0] * g.theta_jac[i][c];
                jv[1][c] = own * de[1] + p.distal.com * dn[1] * g.theta_jac[i][c];
            }
            (p.distal, jv, g.theta_jac[i])
        };
        let end = (
            LinkData {
                mass: p.end_mass,
                com: 0.0,
                inertia: 0.0,
            },
            g.jac,
            [0.0; 2],
        );
        [prox(0), prox(1), dist(0), dist(1), end]
    }

    /// Reference `M(q)`: the sum over [`Self::bodies`] as written in the module docs.
    #[cfg(test)]
    fn mass_matrix_reference(&self, g: &Geometry) -> Mat2 {
        let mut m = [[0.0; 2]; 2];
        for (link, jv, jw) in self.bodies(g) {
            for r in 0..2 {
                for c in 0..2 {
                    m[r][c] += link.mass * (jv[0][r] * jv[0][c] + jv[1][r] * jv[1][c])
                        + link.inertia * jw[r] * jw[c];
                }
            }
        }
        let jr = self.params.motor.reflected_inertia();
        m[0][0] += jr;
        m[1][1] += jr;
        m
    }

    /// Reference `h(q, q̇)` over [`Self::bodies`] (module docs).
    #[cfg(test)]
    fn bias_reference(&self, s: &PlantState, g: &Geometry) -> [f64; 2] {
        let p = &self.params;
        let qd = s.qd;
        let thd = [0, 1].map(|i| g.theta_jac[i][0] * qd[0] + g.theta_jac[i][1] * qd[1]);
        let u = g.u;
        let n = u.map(rot90);
        let ee0 = [0, 1].map(|i| {
            let c = g.cq[i];
            [-p.l1 * qd[i] * qd[i] * c[0], -p.l1 * qd[i] * qd[i] * c[1]]
        });
        let umat = [[u[0][0], u[0][1]], [u[1][0], u[1][1]]];
        let rhs = [0, 1].map(|i| dot(u[i], ee0[i]) - p.l2 * thd[i] * thd[i]);
        let pdd0 = solve2(umat, rhs);
        let thdd0 = [0, 1].map(|i| dot(n[i], [pdd0[0] - ee0[i][0], pdd0[1] - ee0[i][1]]) / p.l2);
        let mut h = [0.0; 2];
        for i in 0..2 {
            let c = g.cq[i];
            let a0 = [
                -p.proximal.com * qd[i] * qd[i] * c[0],
                -p.proximal.com * qd[i] * qd[i] * c[1],
            ];
            let d = rot90(c);
            h[i] += p.proximal.mass * p.proximal.com * dot(d, a0);
        }
        let bodies = self.bodies(g);
        for i in 0..2 {
            let a0 = [
                ee0[i][0] + p.distal.com * (thdd0[i] * n[i][0] - thd[i] * thd[i] * u[i][0]),
                ee0[i][1] + p.distal.com * (thdd0[i] * n[i][1] - thd[i] * thd[i] * u[i][1]),
            ];
            let (link, jv, jw) = bodies[2 + i];
            for r in 0..2 {
                h[r] += link.mass * (jv[0][r] * a0[0] + jv[1][r] * a0[1])
                    + link.inertia * jw[r] * thdd0[i];
            }
        }
        for r in 0..2 {
            h[r] += p.end_mass * (g.jac[0][r] * pdd0[0] + g.jac[1][r] * pdd0[1]);
        }
        h
    }

    /// Reference gravity torque over [`Self::bodies`].
    #[cfg(test)]
    fn gravity_reference(&self, g: &Geometry) -> [f64; 2] {
        let gr = self.params.gravity;
        let mut t = [0.0; 2];
        if gr == [0.0, 0.0] {
            return t;
        }
        for (link, jv, _) in self.bodies(g) {
            for (r, tr) in t.iter_mut().enumerate() {
                *tr += link.mass * (jv[0][r] * gr[0] + jv[1][r] * gr[1]);
            }
        }
        t
    }

    /// The non-zero body Jacobians at `g`: the proximal CoM directions and the distal links'
    /// CoM Jacobians (the distal angular rows are `g.theta_jac`, the end mass's is `g.jac`).
    #[inline(always)]
    fn body_jacobians(&self, g: &Geometry) -> BodyJacobians {
        let p = &self.params;
        let pc = p.proximal.com;
        let dc = p.distal.com;
        let prox = [0, 1].map(|i| [pc * -g.cq[i][1], pc * g.cq[i][0]]);
        // Written out per link (not `[0, 1].map`): the compiler did not inline the array
        // map's closure here (2.6 M instructions per simulated second of Exp-1 in calls).
        let dist_of = |i: usize| {
            let de = rot90(g.cq[i]);
            let dn = [dc * -g.u[i][1], dc * g.u[i][0]];
            let tj = g.theta_jac[i];
            let mut jv = [
                [dn[0] * tj[0], dn[0] * tj[1]],
                [dn[1] * tj[0], dn[1] * tj[1]],
            ];
            // Column `i` has the own elbow's velocity `l1 perp(q_i)` too.
            jv[0][i] += p.l1 * de[0];
            jv[1][i] += p.l1 * de[1];
            jv
        };
        let dist = [dist_of(0), dist_of(1)];
        BodyJacobians { prox, dist }
    }

    /// `M(q)` from the body Jacobians: the sum of the module docs over the five bodies and the
    /// rotors, without the products with the structural zeros (the proximal links move with
    /// their own joint only, the end mass has no rotational inertia).
    #[inline(always)]
    fn mass_matrix_from(&self, g: &Geometry, b: &BodyJacobians) -> Mat2 {
        let p = &self.params;
        let (pm, pi) = (p.proximal.mass, p.proximal.inertia);
        let (dm, di) = (p.distal.mass, p.distal.inertia);
        let em = p.end_mass;
        let prox = |i: usize| {
            let v = b.prox[i];
            pm * (v[0] * v[0] + v[1] * v[1]) + pi
        };
        // Body term `m (J_vᵀ J_v)_rc + I (J_ωᵀ J_ω)_rc` in the reference's evaluation order
        // (`I ω_r ω_c` is rounded as `(I ω_r) ω_c`, so the off-diagonals are both computed).
        let term = |m: f64, jv: &Mat2, inertia: f64, jw: [f64; 2], r: usize, c: usize| {
            m * (jv[0][r] * jv[0][c] + jv[1][r] * jv[1][c]) + inertia * jw[r] * jw[c]
        };
        let end = |r: usize, c: usize| em * (g.jac[0][r] * g.jac[0][c] + g.jac[1][r] * g.jac[1][c]);
        let mut m = [[0.0; 2]; 2];
        for r in 0..2 {
            for c in 0..2 {
                let mut acc = if r == c { prox(r) } else { 0.0 };
                acc += term(dm, &b.dist[0], di, g.theta_jac[0], r, c);
                acc += term(dm, &b.dist[1], di, g.theta_jac[1], r, c);
                acc += end(r, c);
                m[r][c] = acc;
            }
        }
        let jr = p.motor.reflected_inertia();
        m[0][0] += jr;
        m[1][1] += jr;
        m
    }

    /// Joint-space inertia `M(q)` (kg·m²), including the reflected rotors.
    pub fn mass_matrix(&self, q: [f64; 2]) -> Result<Mat2, AssemblyFault> {
        let g = self.geometry(q)?;
        Ok(self.mass_matrix_at(&g))
    }

    /// [`mass_matrix`](Self::mass_matrix) with the geometry at `q` already evaluated.
    pub fn mass_matrix_at(&self, g: &Geometry) -> Mat2 {
        self.mass_matrix_from(g, &self.body_jacobians(g))
    }

    /// Velocity-product (Coriolis and centrifugal) torque `h(q, q̇)`, N·m, exact (module docs).
    #[inline(always)]
    fn bias_from(&self, s: &PlantState, g: &Geometry, b: &BodyJacobians) -> [f64; 2] {
        let p = &self.params;
        let qd = s.qd;
        let (l1, l2) = (p.l1, p.l2);
        let thd = [0, 1].map(|i| g.theta_jac[i][0] * qd[0] + g.theta_jac[i][1] * qd[1]);
        let u = g.u;
        // Elbow accelerations at q̈ = 0.
        let ee0 = [0, 1].map(|i| {
            let w = -l1 * qd[i] * qd[i];
            [w * g.cq[i][0], w * g.cq[i][1]]
        });
        // u_i · P̈⁰ = u_i · Ë⁰_i − l2 θ̇_i².
        let rhs = [0, 1].map(|i| dot(u[i], ee0[i]) - l2 * thd[i] * thd[i]);
        let pdd0 = solve2(u, rhs);
        // n_i = perp(u_i).
        let thdd0 = [0, 1]
            .map(|i| (-u[i][1] * (pdd0[0] - ee0[i][0]) + u[i][0] * (pdd0[1] - ee0[i][1])) / l2);
        // Proximal links: CoM acceleration at q̈ = 0 is centripetal, orthogonal to J_v (the
        // product is kept: it is zero only up to rounding).
        let (pm, pc) = (p.proximal.mass, p.proximal.com);
        let mut h = [0.0; 2];
        for i in 0..2 {
            let c = g.cq[i];
            let w = -pc * qd[i] * qd[i];
            let a0 = [w * c[0], w * c[1]];
            h[i] += pm * pc * (-c[1] * a0[0] + c[0] * a0[1]);
        }
        // Distal links.
        let (dm, dc, di) = (p.distal.mass, p.distal.com, p.distal.inertia);
        for i in 0..2 {
            let tt = thd[i] * thd[i];
            let a0 = [
                ee0[i][0] + dc * (thdd0[i] * -u[i][1] - tt * u[i][0]),
                ee0[i][1] + dc * (thdd0[i] * u[i][0] - tt * u[i][1]),
            ];
            let jv = &b.dist[i];
            let jw = g.theta_jac[i];
            for r in 0..2 {
                h[r] += dm * (jv[0][r] * a0[0] + jv[1][r] * a0[1]) + di * jw[r] * thdd0[i];
            }
        }
        // End mass.
        for r in 0..2 {
            h[r] += p.end_mass * (g.jac[0][r] * pdd0[0] + g.jac[1][r] * pdd0[1]);
        }
        h
    }

    /// Coriolis and centrifugal torque `h(q, q̇)`, N·m.
    pub fn bias(&self, s: &PlantState) -> Result<[f64; 2], AssemblyFault> {
        let g = self.geometry(s.q)?;
        Ok(self.bias_from(s, &g, &self.body_jacobians(&g)))
    }

    /// Gravity torque `τ_g = Σ m_b J_{v,b}ᵀ g`, N·m (zero with the default horizontal plane).
    #[inline]
    fn gravity_from(&self, g: &Geometry, b: &BodyJacobians) -> [f64; 2] {
        let p = &self.params;
        let gr = p.gravity;
        let mut t = [0.0; 2];
        if gr[0] == 0.0 && gr[1] == 0.0 {
            return t;
        }
        for (i, ti) in t.iter_mut().enumerate() {
            *ti += p.proximal.mass * (b.prox[i][0] * gr[0] + b.prox[i][1] * gr[1]);
        }
        for jv in &b.dist {
            for (r, tr) in t.iter_mut().enumerate() {
                *tr += p.distal.mass * (jv[0][r] * gr[0] + jv[1][r] * gr[1]);
            }
        }
        for (r, tr) in t.iter_mut().enumerate() {
            *tr += p.end_mass * (g.jac[0][r] * gr[0] + g.jac[1][r] * gr[1]);
        }
        t
    }

    /// Kinetic energy `½ q̇ᵀ M q̇`, J.
    pub fn kinetic_energy(&self, s: &PlantState) -> Result<f64, AssemblyFault> {
        let m = self.mass_matrix(s.q)?;
        let v = s.qd;
        Ok(0.5 * (m[0][0] * v[0] * v[0] + 2.0 * m[0][1] * v[0] * v[1] + m[1][1] * v[1] * v[1]))
    }

    /// Joint acceleration `q̈` for drive torque `tau` (N·m), the force `f_env` the environment
    /// exerts on the end effector (N, base frame), and friction on or off.
    pub fn acceleration(
        &self,
        s: &PlantState,
        tau: [f64; 2],
        f_env: [f64; 2],
        friction: bool,
    ) -> Result<[f64; 2], AssemblyFault> {
        let g = self.geometry(s.q)?;
        Ok(self.acceleration_at(s, &g, tau, f_env, friction))
    }

    /// [`acceleration`](Self::acceleration) with the geometry at `s.q` already evaluated:
    /// one evaluation of the body Jacobians for `M`, `h` and `τ_g`, then the 2 × 2 solve by
    /// Cramer's rule.
    #[inline(always)]
    pub fn acceleration_at(
        &self,
        s: &PlantState,
        g: &Geometry,
        tau: [f64; 2],
        f_env: [f64; 2],
        friction: bool,
    ) -> [f64; 2] {
        let fr = self.friction_torque(s.qd, friction);
        self.acceleration_with_friction(s, g, tau, f_env, fr)
    }

    /// The joints' friction torques `τ_f(q̇)` (N·m), zero with friction off.
    #[inline(always)]
    pub(crate) fn friction_torque(&self, qd: [f64; 2], friction: bool) -> [f64; 2] {
        let motor = &self.params.motor;
        if friction {
            [motor.friction(qd[0]), motor.friction(qd[1])]
        } else {
            [0.0; 2]
        }
    }

    /// [`acceleration_at`](Self::acceleration_at) with the friction torques `fr` (N·m, from
    /// [`Self::friction_torque`]) already evaluated. The simulator evaluates them before the
    /// geometry: their libm calls (`tanh`) then find no geometry and no body Jacobians in
    /// registers to save.
    #[inline(always)]
    pub(crate) fn acceleration_with_friction(
        &self,
        s: &PlantState,
        g: &Geometry,
        tau: [f64; 2],
        f_env: [f64; 2],
        fr: [f64; 2],
    ) -> [f64; 2] {
        let b = self.body_jacobians(g);
        let m = self.mass_matrix_from(g, &b);
        let h = self.bias_from(s, g, &b);
        let tg = self.gravity_from(g, &b);
        let mut rhs = [0.0; 2];
        for i in 0..2 {
            let text = g.jac[0][i] * f_env[0] + g.jac[1][i] * f_env[1];
            rhs[i] = tau[i] - h[i] - fr[i] + text + tg[i];
        }
        solve2(m, rhs)
    }
}

/// The body Jacobians of [`PantographPlant`] that are not structurally zero.
struct BodyJacobians {
    /// CoM velocity of proximal link `i` per unit `q̇_i`, m/rad.
    prox: [Vec2; 2],
    /// CoM velocity Jacobian of distal link `i`, m/rad.
    dist: [Mat2; 2],
}

/// End-effector velocity `Ṗ = J q̇`, m/s.
pub fn task_velocity(g: &Geometry, qd: [f64; 2]) -> Vec2 {
    [
        g.jac[0][0] * qd[0] + g.jac[0][1] * qd[1],
        g.jac[1][0] * qd[0] + g.jac[1][1] * qd[1],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobian_matches_finite_differences() {
        let plant = PantographPlant::new(PlantParams::paper());
        let q = plant.inverse([0.02, 0.28]).unwrap();
        let g = plant.geometry(q).unwrap();
        let eps = 1e-7;
        for c in 0..2 {
            let mut qp = q;
            qp[c] += eps;
            let mut qm = q;
            qm[c] -= eps;
            let (gp, gm) = (plant.geometry(qp).unwrap(), plant.geometry(qm).unwrap());
            for r in 0..2 {
                let fd = (gp.p[r] - gm.p[r]) / (2.0 * eps);
                assert!((fd - g.jac[r][c]).abs() < 1e-7, "J[{r}][{c}]");
                let fd = (gp.theta()[r] - gm.theta()[r]) / (2.0 * eps);
                assert!((fd - g.theta_jac[r][c]).abs() < 1e-6, "Θ[{r}][{c}]");
            }
        }
    }

    /// The fused evaluation (`body_jacobians` once for `M`, `h`, `τ_g`, structural zeros
    /// skipped) against the straightforward sums over the five bodies: bitwise equal over
    /// the workspace, velocities of both signs, and with gravity in the plane.
    #[test]
    fn fused_dynamics_equals_reference_bitwise() {
        let mut params = PlantParams::paper();
        let mut checked = 0;
        for gravity in [[0.0, 0.0], [0.3, -9.81]] {
            params.gravity = gravity;
            let plant = PantographPlant::new(params);
            for ix in -8..=8 {
                for iy in 0..=12 {
                    let target = [0.012 * f64::from(ix), 0.20 + 0.012 * f64::from(iy)];
                    let Some(q) = plant.inverse(target) else {
                        continue;
                    };
                    let g = plant.geometry(q).unwrap();
                    let bits = |m: Mat2| m.map(|r| r.map(f64::to_bits));
                    assert_eq!(
                        bits(plant.mass_matrix_at(&g)),
                        bits(plant.mass_matrix_reference(&g))
                    );
                    let b = plant.body_jacobians(&g);
                    assert_eq!(
                        plant.gravity_from(&g, &b).map(f64::to_bits),
                        plant.gravity_reference(&g).map(f64::to_bits)
                    );
                    for qd in [[0.0, 0.0], [1.3, -0.7], [-4.1, 2.9], [0.02, 7.5]] {
                        let s = PlantState { q, qd };
                        assert_eq!(
                            plant.bias(&s).unwrap().map(f64::to_bits),
                            plant.bias_reference(&s, &g).map(f64::to_bits),
                            "{q:?} {qd:?}"
                        );
                    }
                    checked += 1;
                }
            }
        }
        assert!(checked > 200, "{checked} configurations");
    }

    #[test]
    fn bias_matches_lagrange_by_finite_differences() {
        // h = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q, by central differences.
        let plant = PantographPlant::new(PlantParams::paper());
        let q = plant.inverse([-0.01, 0.30]).unwrap();
        let qd = [1.3, -0.7];
        let eps = 1e-6;
        let m_at = |q: [f64; 2]| plant.mass_matrix(q).unwrap();
        let qp = [q[0] + eps * qd[0], q[1] + eps * qd[1]];
        let qm = [q[0] - eps * qd[0], q[1] - eps * qd[1]];
        let (mp, mm) = (m_at(qp), m_at(qm));
        let mut h = [0.0; 2];
        for r in 0..2 {
            for c in 0..2 {
                h[r] += (mp[r][c] - mm[r][c]) / (2.0 * eps) * qd[c];
            }
            let mut a = q;
            a[r] += eps;
            let mut b = q;
            b[r] -= eps;
            let e = |m: Mat2| {
                m[0][0] * qd[0] * qd[0] + 2.0 * m[0][1] * qd[0] * qd[1] + m[1][1] * qd[1] * qd[1]
            };
            h[r] -= 0.5 * (e(m_at(a)) - e(m_at(b))) / (2.0 * eps);
        }
        let exact = plant.bias(&PlantState { q, qd }).unwrap();
        for r in 0..2 {
            assert!(
                (h[r] - exact[r]).abs() < 1e-7 * (1.0 + exact[r].abs()),
                "{h:?} vs {exact:?}"
            );
        }
    }
}
