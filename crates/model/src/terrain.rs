//! The ground: a floor at z = 0 plus planar patches (footholds, slopes, stair treads,
//! obstacles). Shared by the planner (ground under each foothold, eqs. 1–3) and the simulator
//! (sphere-against-ground contact geometry, App. C).

use nalgebra::Vector3;

/// A planar rectangle of ground, seen from above as `[x_min, x_max] × [y_min, y_max]`.
///
/// Its surface is `z = z0 + tan(slope) · (x − x_ref)`: it is pitched about the y axis only.
/// `slope` is the paper's ground angle q_g (eq. 1): positive rises toward +x (toe-up for a
/// foot lying on it), the sign convention of the figures' foot angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Patch {
    /// Lower x bound, m.
    pub x_min: f64,
    /// Upper x bound, m.
    pub x_max: f64,
    /// Lower y bound, m.
    pub y_min: f64,
    /// Upper y bound, m.
    pub y_max: f64,
    /// Surface height at `x = x_ref`, m.
    pub z0: f64,
    /// Reference abscissa of `z0`, m.
    pub x_ref: f64,
    /// Ground angle q_g, rad; positive rises toward +x.
    pub slope: f64,
}

impl Patch {
    /// A level rectangle at height `z`.
    pub fn level(x_min: f64, x_max: f64, y_min: f64, y_max: f64, z: f64) -> Patch {
        Patch {
            x_min,
            x_max,
            y_min,
            y_max,
            z0: z,
            x_ref: x_min,
            slope: 0.0,
        }
    }

    /// Whether `(x, y)` lies over the patch (bounds included).
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x >= self.x_min && x <= self.x_max && y >= self.y_min && y <= self.y_max
    }

    /// Surface height above `(x, ·)`, m.
    pub fn height(&self, x: f64) -> f64 {
        self.z0 + self.slope.tan() * (x - self.x_ref)
    }
}

/// The ground under a point: height, ground angle and upward unit normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// Height of the surface, m.
    pub z: f64,
    /// Ground angle q_g about y, rad (positive rises toward +x).
    pub slope: f64,
    /// Upward unit normal, `(−sin q_g, 0, cos q_g)`.
    pub normal: Vector3<f64>,
}

/// The whole ground: a level floor at z = 0 with patches on it. Inside a patch its plane is
/// the ground; where patches overlap, the highest counts. Vertical faces (stair risers, obstacle sides) are not modelled.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Terrain {
    /// Patches in any order.
    pub patches: Vec<Patch>,
}

impl Terrain {
    /// Level ground at z = 0.
    pub fn flat() -> Terrain {
        Terrain::default()
    }

    /// Ground under `(x, y)`: the highest patch containing the point, or the floor where
    /// no patch does (a patch replaces the floor, so a downhill patch may dip below z = 0).
    pub fn surface(&self, x: f64, y: f64) -> Surface {
        let mut best: Option<&Patch> = None;
        for p in &self.patches {
            if p.contains(x, y) && best.is_none_or(|b| p.height(x) > b.height(x)) {
                best = Some(p);
            }
        }
        match best {
            None => Surface {
                z: 0.0,
                slope: 0.0,
                normal: Vector3::z(),
            },
            Some(p) => Surface {
                z: p.height(x),
                slope: p.slope,
                normal: Vector3::new(-p.slope.sin(), 0.0, p.slope.cos()),
            },
        }
    }

    /// Height of the ground under `(x, y)`, m.
    pub fn height(&self, x: f64, y: f64) -> f64 {
        self.surface(x, y).z
    }

    /// Whether the ground is the plain floor everywhere.
    pub fn is_flat(&self) -> bool {
        self.patches.iter().all(|p| p.z0 == 0.0 && p.slope == 0.0)
    }

    /// A straight staircase: `count` treads of depth `tread`, each `rise` higher than the one
    /// before, the first starting at `x_start`; the top tread extends `top_length` further.
    pub fn stairs(
        x_start: f64,
        tread: f64,
        rise: f64,
        count: usize,
        top_length: f64,
        half_width: f64,
    ) -> Terrain {
        let patches = (0..count)
            .map(|i| {
                let x0 = x_start + i as f64 * tread;
                let len = if i + 1 == count {
                    tread + top_length
                } else {
                    tread
                };
                Patch::level(x0, x0 + len, -half_width, half_width, (i + 1) as f64 * rise)
            })
            .collect();
        Terrain { patches }
    }
}
