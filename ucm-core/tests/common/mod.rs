//! Plants written for the tests: point masses with spring-damper walls (8), and a planar 2-link
//! arm. Integrated with 20 semi-implicit Euler substeps per control period, torque held.
#![allow(dead_code)]

use ucm_core::nalgebra::DMatrix;
use ucm_core::{Kinematics, KinematicsDims, KinematicsFault, TickInput, TickOutput, Umc};

/// A unilateral spring-damper wall on one task axis (8): the obstacle occupies
/// `dir · (x_axis − pos) > 0`; it pushes back, never pulls.
#[derive(Clone, Copy, Debug)]
pub struct Wall {
    pub axis: usize,
    pub pos: f64,
    pub dir: f64,
    pub k: f64,
    pub d: f64,
}

impl Wall {
    pub fn new(axis: usize, pos: f64, dir: f64) -> Self {
        Self {
            axis,
            pos,
            dir,
            k: 5000.0,
            d: 17.0,
        }
    }

    /// Force the robot exerts on the wall along the axis (signed, paper convention).
    pub fn force(&self, x: &[f64], xd: &[f64]) -> f64 {
        let pen = self.dir * (x[self.axis] - self.pos);
        if pen <= 0.0 {
            return 0.0;
        }
        let f = self.k * pen + self.d * self.dir * xd[self.axis];
        self.dir * f.max(0.0)
    }
}

/// Point masses on `n` axes (x = q), optional constant disturbance force per axis.
#[derive(Clone, Debug)]
pub struct PointMass {
    pub mass: Vec<f64>,
    pub walls: Vec<Wall>,
    pub disturbance: Vec<f64>,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
}

impl PointMass {
    pub fn new(mass: &[f64], q0: &[f64]) -> Self {
        Self {
            mass: mass.to_vec(),
            walls: Vec::new(),
            disturbance: vec![0.0; mass.len()],
            q: q0.to_vec(),
            qd: vec![0.0; mass.len()],
        }
    }

    pub fn contact_force(&self) -> Vec<f64> {
        let mut f = vec![0.0; self.mass.len()];
        for w in &self.walls {
            f[w.axis] += w.force(&self.q, &self.qd);
        }
        f
    }

    /// Advances one control period with the torque held.
    pub fn advance(&mut self, tau: &[f64], dt: f64) {
        let sub = 20;
        let h = dt / sub as f64;
        for _ in 0..sub {
            let f = self.contact_force();
            for i in 0..self.mass.len() {
                let acc = (tau[i] - f[i] - self.disturbance[i]) / self.mass[i];
                self.qd[i] += h * acc;
                self.q[i] += h * self.qd[i];
            }
        }
    }
}

/// References for one tick.
pub struct Reference {
    pub x: Vec<f64>,
    pub xd: Vec<f64>,
    pub xdd: Vec<f64>,
    pub f_pos: Vec<f64>,
    pub f_neg: Vec<f64>,
}

impl Reference {
    pub fn hold(x: &[f64], f: f64) -> Self {
        let m = x.len();
        Self {
            x: x.to_vec(),
            xd: vec![0.0; m],
            xdd: vec![0.0; m],
            f_pos: vec![f; m],
            f_neg: vec![-f; m],
        }
    }
}

/// One logged tick.
#[derive(Clone, Debug)]
pub struct Sample {
    pub t: f64,
    pub q: Vec<f64>,
    pub e: Vec<f64>,
    pub sigma: Vec<f64>,
    pub force: Vec<f64>,
    pub torque: Vec<f64>,
    pub modes_force: Vec<bool>,
    pub xd: Vec<f64>,
}

/// Runs a point-mass plant (x = q) under `umc` for `steps` periods. `reference(t)` gives the
/// references; the measured force is the exact contact force (ideal sensor).
pub fn run_point_mass<K: Kinematics, I: ucm_core::NominalInertia>(
    umc: &Umc<K, I>,
    plant: &mut PointMass,
    steps: usize,
    dt: f64,
    mut reference: impl FnMut(f64) -> Reference,
    mut each: impl FnMut(&mut PointMass, f64),
) -> Vec<Sample> {
    let mut state = umc.new_state();
    let mut out: TickOutput = umc.new_output();
    let mut log = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as f64 * dt;
        each(plant, t);
        let r = reference(t);
        let f = plant.contact_force();
        let input = TickInput {
            q: &plant.q,
            qd: &plant.qd,
            x_ref: &r.x,
            xd_ref: &r.xd,
            xdd_ref: &r.xdd,
            f_pos: &r.f_pos,
            f_neg: &r.f_neg,
            force: Some(&f),
            dt,
        };
        umc.step(&mut state, &input, &mut out).expect("tick");
        log.push(Sample {
            t,
            q: plant.q.clone(),
            e: out.e.clone(),
            sigma: out.sigma_x.clone(),
            force: f.clone(),
            torque: out.torque.clone(),
            modes_force: out.mode.iter().map(|m| m.is_force()).collect(),
            xd: out.xd.clone(),
        });
        plant.advance(&out.torque, dt);
    }
    log
}

/// Planar 2-link arm, revolute joints about z, point masses at the link ends.
#[derive(Clone, Copy, Debug)]
pub struct TwoLink {
    pub l1: f64,
    pub l2: f64,
}

impl TwoLink {
    pub fn fk(&self, q: &[f64]) -> [f64; 2] {
        let (c1, s1) = (q[0].cos(), q[0].sin());
        let (c12, s12) = ((q[0] + q[1]).cos(), (q[0] + q[1]).sin());
        [self.l1 * c1 + self.l2 * c12, self.l1 * s1 + self.l2 * s12]
    }

    pub fn jac(&self, q: &[f64]) -> [[f64; 2]; 2] {
        let (s1, c1) = (q[0].sin(), q[0].cos());
        let (s12, c12) = ((q[0] + q[1]).sin(), (q[0] + q[1]).cos());
        [
            [-self.l1 * s1 - self.l2 * s12, -self.l2 * s12],
            [self.l1 * c1 + self.l2 * c12, self.l2 * c12],
        ]
    }
}

impl Kinematics for TwoLink {
    type Scratch = ();
    fn new_scratch(&self) {}
    fn dims(&self) -> KinematicsDims {
        KinematicsDims::vector(2, 2)
    }
    fn forward(
        &self,
        _: &mut (),
        q: &[f64],
        x: &mut [f64],
        jacobian: &mut DMatrix<f64>,
    ) -> Result<(), KinematicsFault> {
        let p = self.fk(q);
        x.copy_from_slice(&p);
        let j = self.jac(q);
        for r in 0..2 {
            for c in 0..2 {
                jacobian[(r, c)] = j[r][c];
            }
        }
        Ok(())
    }
}

/// True dynamics of the 2-link arm with point masses `m1`, `m2` at the link ends and rotor
/// inertia `jm` on each joint: `M(q) q̈ + C(q, q̇) q̇ = τ − Jᵀ F`.
#[derive(Clone, Debug)]
pub struct TwoLinkPlant {
    pub arm: TwoLink,
    pub m1: f64,
    pub m2: f64,
    pub jm: f64,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub walls: Vec<Wall>,
}

impl TwoLinkPlant {
    pub fn mass_matrix(&self, q: &[f64]) -> [[f64; 2]; 2] {
        let (l1, l2, m1, m2) = (self.arm.l1, self.arm.l2, self.m1, self.m2);
        let c2 = q[1].cos();
        let m11 = (m1 + m2) * l1 * l1 + m2 * l2 * l2 + 2.0 * m2 * l1 * l2 * c2 + self.jm;
        let m12 = m2 * l2 * l2 + m2 * l1 * l2 * c2;
        let m22 = m2 * l2 * l2 + self.jm;
        [[m11, m12], [m12, m22]]
    }

    pub fn task_force(&self) -> Vec<f64> {
        let x = self.arm.fk(&self.q);
        let j = self.arm.jac(&self.q);
        let xd = [
            j[0][0] * self.qd[0] + j[0][1] * self.qd[1],
            j[1][0] * self.qd[0] + j[1][1] * self.qd[1],
        ];
        let mut f = vec![0.0; 2];
        for w in &self.walls {
            f[w.axis] += w.force(&x, &xd);
        }
        f
    }

    pub fn advance(&mut self, tau: &[f64], dt: f64) {
        let sub = 20;
        let h = dt / sub as f64;
        for _ in 0..sub {
            let f = self.task_force();
            let j = self.arm.jac(&self.q);
            let m = self.mass_matrix(&self.q);
            let hh = -self.m2 * self.arm.l1 * self.arm.l2 * self.q[1].sin();
            let (qd1, qd2) = (self.qd[0], self.qd[1]);
            let c = [hh * (2.0 * qd1 * qd2 + qd2 * qd2), -hh * qd1 * qd1];
            let rhs = [
                tau[0] - c[0] - (j[0][0] * f[0] + j[1][0] * f[1]),
                tau[1] - c[1] - (j[0][1] * f[0] + j[1][1] * f[1]),
            ];
            let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
            let a0 = (m[1][1] * rhs[0] - m[0][1] * rhs[1]) / det;
            let a1 = (-m[1][0] * rhs[0] + m[0][0] * rhs[1]) / det;
            self.qd[0] += h * a0;
            self.qd[1] += h * a1;
            self.q[0] += h * self.qd[0];
            self.q[1] += h * self.qd[1];
        }
    }
}

pub fn rms(v: impl IntoIterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v {
        s += x * x;
        n += 1;
    }
    (s / n.max(1) as f64).sqrt()
}
