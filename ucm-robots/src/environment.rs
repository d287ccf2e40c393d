//! Environments: rigid obstacles with a penalty contact, the spring-damper (8) of the paper.
//!
//! Each [`Shape`] gives, at a point, the penetration depth `δ ≥ 0` (m), the outward unit
//! normal `n` (pointing out of the obstacle, towards the robot) and the surface velocity
//! (m/s). [`Obstacle`] turns them into a force:
//!
//! $$F_n = \max(0,\; K_e\,\delta + D_e\,\dot\delta), \qquad
//! \dot\delta = -(v - v_s)\cdot n,$$
//!
//! unilateral (it never pulls), plus optional Coulomb friction along the surface,
//! smoothed: $F_t = -\mu F_n \tanh(|v_t|/v_\mu)\, \hat v_t$. The force **on the robot** is
//! $F_n n + F_t$; the force the robot exerts on the obstacle (the paper's `F_e`, (1), (8)) is
//! its negative.
//!
//! Shapes are 3-D; planar shapes ignore `z` (use `z = 0`). All shapes translate rigidly with
//! their `velocity` (default zero: static).

/// Contact parameters. Defaults: [`ContactParams::paper`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactParams {
    /// Environment stiffness `K_e`, N/m. Default 5000 (paper, Table 1 `K_en`).
    pub stiffness: f64,
    /// Environment damping `D_e`, N·s/m. Default 17 (paper, Table 1 `D_en`).
    pub damping: f64,
    /// Coulomb friction coefficient μ (dimensionless). Default 0 (frictionless).
    pub friction: f64,
    /// Velocity scale of the smoothed friction, m/s. Default 1e-3.
    pub friction_smoothing: f64,
}

impl ContactParams {
    /// `K_e = 5000 N/m`, `D_e = 17 N·s/m`, no friction.
    pub fn paper() -> Self {
        Self {
            stiffness: 5000.0,
            damping: 17.0,
            friction: 0.0,
            friction_smoothing: 1e-3,
        }
    }
}

impl Default for ContactParams {
    fn default() -> Self {
        Self::paper()
    }
}

/// Penetration of a point into a shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Penetration {
    /// Depth `δ > 0`, m.
    pub depth: f64,
    /// Outward unit normal (out of the obstacle).
    pub normal: [f64; 3],
    /// Velocity of the obstacle's surface at the contact, m/s.
    pub surface_velocity: [f64; 3],
}

/// An obstacle. Planar shapes (`Wall`, `Disk`, `Wedge`) live in the `x`–`y` plane.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// 2-D half-plane: the obstacle is `{p : (p − point) · normal ≤ 0}`, `normal` the outward
    /// unit normal. Exp-1: `point = (0, 0.27)`, `normal = (0, −1)` (obstacle `y ≥ 0.27`).
    Wall {
        /// A point on the surface, m.
        point: [f64; 2],
        /// Outward unit normal.
        normal: [f64; 2],
    },
    /// 2-D disk (solid). Exp-2: centre `(0, 0.32)`, radius 0.05.
    Disk {
        /// Centre, m.
        center: [f64; 2],
        /// Radius, m.
        radius: f64,
    },
    /// 2-D triangular wedge: the obstacle is
    /// `{p : a·(p − apex) ≥ |b·(p − apex)| cot(half_angle), a·(p − apex) ≤ height}` with `a`
    /// the unit `axis` (the bisector, pointing into the obstacle) and `b` its normal: two faces
    /// leave the apex at `±half_angle` from the bisector, a third closes the triangle. Exp-3:
    /// apex `(0, 0.275)`, axis `(0, 1)`, half angle 45° (faces at ±45°, obstacle above both).
    Wedge {
        /// Apex, m.
        apex: [f64; 2],
        /// Unit vector from the apex into the obstacle (the bisector).
        axis: [f64; 2],
        /// Angle between the bisector and each face, rad (π/4: a right-angled edge).
        half_angle: f64,
        /// Extent along `axis`, m (closes the triangle; only the outline and deep points use
        /// it).
        height: f64,
    },
    /// 3-D half-space `{p : (p − point) · normal ≤ 0}`.
    Plane {
        /// A point on the surface, m.
        point: [f64; 3],
        /// Outward unit normal.
        normal: [f64; 3],
    },
    /// 3-D solid sphere.
    Sphere {
        /// Centre, m.
        center: [f64; 3],
        /// Radius, m.
        radius: f64,
    },
    /// 3-D axis-aligned solid box.
    Box {
        /// Centre, m.
        center: [f64; 3],
        /// Half extents along x, y, z, m.
        half_extents: [f64; 3],
    },
}

fn sub3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm3(a: [f64; 3]) -> f64 {
    dot3(a, a).sqrt()
}

impl Shape {
    /// The Exp-1 wall `y ≥ 0.27`.
    pub fn exp1_wall() -> Self {
        Shape::Wall {
            point: [0.0, 0.27],
            normal: [0.0, -1.0],
        }
    }

    /// The Exp-2 disk: radius 0.05 m centred at (0, 0.32).
    pub fn exp2_disk() -> Self {
        Shape::Disk {
            center: [0.0, 0.32],
            radius: 0.05,
        }
    }

    /// The Exp-3 wedge: apex (0, 0.275), faces at ±45°, obstacle above both faces.
    pub fn exp3_wedge() -> Self {
        Shape::Wedge {
            apex: [0.0, 0.275],
            axis: [0.0, 1.0],
            half_angle: core::f64::consts::FRAC_PI_4,
            height: 0.06,
        }
    }

    /// Penetration of the point `p` (m) into the shape displaced by `offset` (m), or `None`
    /// outside.
    #[inline(always)]
    pub fn penetration(&self, p: [f64; 3], offset: [f64; 3]) -> Option<Penetration> {
        let p = sub3(p, offset);
        let zero = [0.0; 3];
        let hit = |depth: f64, normal: [f64; 3]| {
            (depth > 0.0).then_some(Penetration {
                depth,
                normal,
                surface_velocity: zero,
            })
        };
        match *self {
            Shape::Wall { point, normal } => {
                let d = -((p[0] - point[0]) * normal[0] + (p[1] - point[1]) * normal[1]);
                hit(d, [normal[0], normal[1], 0.0])
            }
            Shape::Plane { point, normal } => hit(-dot3(sub3(p, point), normal), normal),
            Shape::Disk { center, radius } => {
                let r = [p[0] - center[0], p[1] - center[1], 0.0];
                let dist = norm3(r);
                let n = if dist > 0.0 {
                    [r[0] / dist, r[1] / dist, 0.0]
                } else {
                    [0.0, -1.0, 0.0]
                };
                hit(radius - dist, n)
            }
            Shape::Sphere { center, radius } => {
                let r = sub3(p, center);
                let dist = norm3(r);
                let n = if dist > 0.0 {
                    [r[0] / dist, r[1] / dist, r[2] / dist]
                } else {
                    [0.0, 0.0, 1.0]
                };
                hit(radius - dist, n)
            }
            Shape::Wedge {
                apex,
                axis,
                half_angle,
                height,
            } => {
                // Faces: outward normals n± = −sin(φ) a ± cos(φ) b, b = a rotated +90°.
                let a = axis;
                let b = [-a[1], a[0]];
                let (s, c) = half_angle.sin_cos();
                let r = [p[0] - apex[0], p[1] - apex[1]];
                let faces = [
                    [-s * a[0] + c * b[0], -s * a[1] + c * b[1]],
                    [-s * a[0] - c * b[0], -s * a[1] - c * b[1]],
                    [a[0], a[1]],
                ];
                let offsets = [0.0, 0.0, height];
                let mut best: Option<(f64, [f64; 2])> = None;
                for (n, off) in faces.iter().zip(offsets) {
                    let d = off - (r[0] * n[0] + r[1] * n[1]);
                    if d <= 0.0 {
                        return None;
                    }
                    if best.is_none_or(|(bd, _)| d < bd) {
                        best = Some((d, *n));
                    }
                }
                best.and_then(|(d, n)| hit(d, [n[0], n[1], 0.0]))
            }
            Shape::Box {
                center,
                half_extents,
            } => {
                let r = sub3(p, center);
                let mut best: Option<(f64, [f64; 3])> = None;
                for k in 0..3 {
                    for sgn in [1.0, -1.0] {
                        let d = half_extents[k] - sgn * r[k];
                        if d <= 0.0 {
                            return None;
                        }
                        if best.is_none_or(|(bd, _)| d < bd) {
                            let mut n = [0.0; 3];
                            n[k] = sgn;
                            best = Some((d, n));
                        }
                    }
                }
                best.and_then(|(d, n)| hit(d, n))
            }
        }
    }

    /// Outline in the `x`–`y` plane for plots (closed polylines repeat their first point), m.
    /// 3-D shapes give their section by `z = 0`; a wall or plane gives a segment of ±`extent`
    /// about its point.
    pub fn outline(&self, extent: f64) -> Vec<[f64; 2]> {
        let circle = |c: [f64; 2], r: f64| {
            (0..=96)
                .map(|k| {
                    let a = 2.0 * core::f64::consts::PI * k as f64 / 96.0;
                    [c[0] + r * a.cos(), c[1] + r * a.sin()]
                })
                .collect::<Vec<_>>()
        };
        match *self {
            Shape::Wall { point, normal } => {
                let t = [-normal[1], normal[0]];
                vec![
                    [point[0] - extent * t[0], point[1] - extent * t[1]],
                    [point[0] + extent * t[0], point[1] + extent * t[1]],
                ]
            }
            Shape::Plane { point, normal } => {
                let t = [-normal[1], normal[0]];
                let n = (t[0] * t[0] + t[1] * t[1]).sqrt();
                if n < 1e-12 {
                    return Vec::new();
                }
                let t = [t[0] / n, t[1] / n];
                vec![
                    [point[0] - extent * t[0], point[1] - extent * t[1]],
                    [point[0] + extent * t[0], point[1] + extent * t[1]],
                ]
            }
            Shape::Disk { center, radius } => circle(center, radius),
            Shape::Sphere { center, radius } => {
                if radius > center[2].abs() {
                    circle(
                        [center[0], center[1]],
                        (radius * radius - center[2] * center[2]).sqrt(),
                    )
                } else {
                    Vec::new()
                }
            }
            Shape::Wedge {
                apex,
                axis,
                half_angle,
                height,
            } => {
                let b = [-axis[1], axis[0]];
                let w = height * half_angle.tan();
                let top = [apex[0] + height * axis[0], apex[1] + height * axis[1]];
                vec![
                    apex,
                    [top[0] + w * b[0], top[1] + w * b[1]],
                    [top[0] - w * b[0], top[1] - w * b[1]],
                    apex,
                ]
            }
            Shape::Box {
                center,
                half_extents: e,
            } => {
                if center[2].abs() > e[2] {
                    return Vec::new();
                }
                let (x, y) = (center[0], center[1]);
                vec![
                    [x - e[0], y - e[1]],
                    [x + e[0], y - e[1]],
                    [x + e[0], y + e[1]],
                    [x - e[0], y + e[1]],
                    [x - e[0], y - e[1]],
                ]
            }
        }
    }
}

/// An obstacle with its contact law.
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacle {
    /// Geometry.
    pub shape: Shape,
    /// Contact law.
    pub contact: ContactParams,
    /// Rigid translation velocity of the obstacle, m/s. Default zero.
    pub velocity: [f64; 3],
}

/// The result of a contact evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ContactForce {
    /// Force the environment exerts on the robot, N.
    pub on_robot: [f64; 3],
    /// Normal force magnitude `F_n ≥ 0`, N.
    pub normal_force: f64,
    /// Penetration depth, m (0 when not touching).
    pub depth: f64,
    /// `true` while the point is inside the obstacle.
    pub touching: bool,
}

impl Obstacle {
    /// A static obstacle with the given shape and contact law.
    pub fn new(shape: Shape, contact: ContactParams) -> Self {
        Self {
            shape,
            contact,
            velocity: [0.0; 3],
        }
    }

    /// Contact force at time `t` (s) on a robot point at `p` (m) moving at `v` (m/s).
    #[inline(always)]
    pub fn force(&self, t: f64, p: [f64; 3], v: [f64; 3]) -> ContactForce {
        let off = [
            self.velocity[0] * t,
            self.velocity[1] * t,
            self.velocity[2] * t,
        ];
        let Some(mut pen) = self.shape.penetration(p, off) else {
            return ContactForce::default();
        };
        pen.surface_velocity = self.velocity;
        let n = pen.normal;
        let rel = sub3(v, pen.surface_velocity);
        let vn = dot3(rel, n);
        let c = &self.contact;
        // δ̇ = −(v − v_s)·n.
        let fn_ = (c.stiffness * pen.depth - c.damping * vn).max(0.0);
        let mut f = [fn_ * n[0], fn_ * n[1], fn_ * n[2]];
        if c.friction > 0.0 && fn_ > 0.0 {
            let vt = [rel[0] - vn * n[0], rel[1] - vn * n[1], rel[2] - vn * n[2]];
            let speed = norm3(vt);
            if speed > 0.0 {
                let mag = c.friction * fn_ * (speed / c.friction_smoothing).tanh();
                for k in 0..3 {
                    f[k] -= mag * vt[k] / speed;
                }
            }
        }
        ContactForce {
            on_robot: f,
            normal_force: fn_,
            depth: pen.depth,
            touching: true,
        }
    }
}
