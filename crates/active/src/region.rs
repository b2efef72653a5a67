//! Task-space regions: axis-aligned boxes sampled on a grid, each with a set of tool orientations
//! (the `[[regions]]` of a scenario file), and the grid poses they give before inverse kinematics.

use crate::error::ActiveError;
use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// How tilts about X and Y combine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Combine {
    /// The base orientation, plus each X tilt alone, plus each Y tilt alone:
    /// `1 + |tilt_x| + |tilt_y|` orientations (default; with +-10 deg: 5).
    #[default]
    Separate,
    /// Every pair `(a, b)` from `{0} + tilt_x` times `{0} + tilt_y`: `(1 + |tilt_x|)(1 + |tilt_y|)`.
    Product,
}

/// Tool orientations of a region: a base orientation and optional tilts about the base frame's X and Y
/// axes (`R = R_y(b) R_x(a) R_0`, angles in degrees).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrientationSpec {
    /// Base orientation as URDF roll-pitch-yaw (fixed axes X, Y, Z), deg (3 entries).
    /// `[0, 180, 0]` points the IRB 1100's `tool0` z axis straight down.
    pub rpy_deg: [f64; 3],
    /// Tilts about the base frame's X axis, deg (0 is implied and must not be listed).
    #[serde(default)]
    pub tilt_x_deg: Vec<f64>,
    /// Tilts about the base frame's Y axis, deg (0 is implied and must not be listed).
    #[serde(default)]
    pub tilt_y_deg: Vec<f64>,
    /// How X and Y tilts combine (default `separate`).
    #[serde(default)]
    pub combine: Combine,
}

impl OrientationSpec {
    /// The orientations, base first, in the order recorded in pools (index = `orientation` field).
    pub fn rotations(&self) -> Vec<Rotation3<f64>> {
        let d = std::f64::consts::PI / 180.0;
        let r0 = Rotation3::from_euler_angles(
            self.rpy_deg[0] * d,
            self.rpy_deg[1] * d,
            self.rpy_deg[2] * d,
        );
        let rx = |a: f64| Rotation3::from_axis_angle(&Vector3::x_axis(), a * d);
        let ry = |b: f64| Rotation3::from_axis_angle(&Vector3::y_axis(), b * d);
        let mut out = vec![r0];
        match self.combine {
            Combine::Separate => {
                out.extend(self.tilt_x_deg.iter().map(|&a| rx(a) * r0));
                out.extend(self.tilt_y_deg.iter().map(|&b| ry(b) * r0));
            }
            Combine::Product => {
                let xs: Vec<f64> = std::iter::once(0.0)
                    .chain(self.tilt_x_deg.iter().copied())
                    .collect();
                let ys: Vec<f64> = std::iter::once(0.0)
                    .chain(self.tilt_y_deg.iter().copied())
                    .collect();
                out.clear();
                for &a in &xs {
                    for &b in &ys {
                        out.push(ry(b) * rx(a) * r0);
                    }
                }
            }
        }
        out
    }

    fn validate(&self, ctx: &str) -> Result<(), ActiveError> {
        let err = |reason: String| {
            Err(ActiveError::InvalidScenario {
                context: format!("{ctx}.orientation"),
                reason,
            })
        };
        if self.rpy_deg.iter().any(|x| !x.is_finite()) {
            return err(format!("rpy_deg {:?} is not finite", self.rpy_deg));
        }
        for (name, v) in [
            ("tilt_x_deg", &self.tilt_x_deg),
            ("tilt_y_deg", &self.tilt_y_deg),
        ] {
            for (i, a) in v.iter().enumerate() {
                if !(a.is_finite() && a.abs() < 90.0 && *a != 0.0) {
                    return err(format!(
                        "{name}[{i}] = {a}: tilts must be finite, non-zero (0 is implied) and below 90 deg"
                    ));
                }
            }
        }
        Ok(())
    }
}

/// `[[regions]]`: an axis-aligned box sampled on a grid, with a set of tool orientations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionSpec {
    /// Region name (e.g. `infeed`).
    pub name: String,
    /// Box centre in the base frame, m (give this or `corner`).
    #[serde(default)]
    pub centre: Option<[f64; 3]>,
    /// Minimum corner of the box in the base frame, m (give this or `centre`).
    #[serde(default)]
    pub corner: Option<[f64; 3]>,
    /// Edge lengths along the base X, Y, Z axes, m (>= 0; 0 with a grid count of 1 gives a plane or line).
    pub size: [f64; 3],
    /// Grid points per axis, >= 1 (1 puts the point at the centre of that axis; otherwise the points
    /// span the box edge to edge).
    pub grid: [usize; 3],
    /// Tool orientations at every grid point.
    pub orientation: OrientationSpec,
}

/// One pose of a region's grid, before IK.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridPose {
    /// Grid index per axis.
    pub grid: [usize; 3],
    /// Index into [`OrientationSpec::rotations`].
    pub orientation: usize,
    /// Tool pose in the base frame (m, rad).
    pub pose: Isometry3<f64>,
}

impl RegionSpec {
    /// Minimum corner of the box, m.
    pub fn min_corner(&self) -> [f64; 3] {
        match (self.corner, self.centre) {
            (Some(c), _) => c,
            (None, Some(c)) => std::array::from_fn(|i| c[i] - 0.5 * self.size[i]),
            (None, None) => [f64::NAN; 3],
        }
    }

    /// Box centre, m.
    pub fn centre_point(&self) -> [f64; 3] {
        let c = self.min_corner();
        std::array::from_fn(|i| c[i] + 0.5 * self.size[i])
    }

    /// The box centre with the base orientation (where the numeric solver starts a pool).
    pub fn centre_pose(&self) -> Isometry3<f64> {
        let c = self.centre_point();
        Isometry3::from_parts(
            Translation3::new(c[0], c[1], c[2]),
            UnitQuaternion::from_rotation_matrix(&self.orientation.rotations()[0]),
        )
    }

    /// Number of poses (grid points times orientations).
    pub fn pose_count(&self) -> usize {
        self.grid.iter().product::<usize>() * self.orientation.rotations().len()
    }

    /// Check the region (`ctx` names it in errors, e.g. `regions[0]`).
    pub fn validate(&self, ctx: &str) -> Result<(), ActiveError> {
        let err = |reason: String| {
            Err(ActiveError::InvalidScenario {
                context: ctx.to_string(),
                reason,
            })
        };
        match (self.centre, self.corner) {
            (Some(_), Some(_)) => return err("give either `centre` or `corner`, not both".into()),
            (None, None) => return err("give `centre` or `corner`".into()),
            (Some(p), None) | (None, Some(p)) => {
                if p.iter().any(|x| !x.is_finite()) {
                    return err(format!("box position {p:?} is not finite"));
                }
            }
        }
        for i in 0..3 {
            if !(self.size[i].is_finite() && self.size[i] >= 0.0) {
                return err(format!(
                    "size[{i}] = {} must be finite and >= 0",
                    self.size[i]
                ));
            }
            if self.grid[i] == 0 {
                return err(format!("grid[{i}] = 0: need at least one point per axis"));
            }
            if self.size[i] == 0.0 && self.grid[i] > 1 {
                return err(format!(
                    "grid[{i}] = {} points on an edge of length 0 would repeat poses",
                    self.grid[i]
                ));
            }
        }
        self.orientation.validate(ctx)
    }

    /// All grid poses: position-major (x slowest, then y, z), orientation fastest.
    pub fn poses(&self) -> Vec<GridPose> {
        let c = self.min_corner();
        let rots: Vec<UnitQuaternion<f64>> = self
            .orientation
            .rotations()
            .iter()
            .map(UnitQuaternion::from_rotation_matrix)
            .collect();
        let coord = |axis: usize, k: usize| {
            if self.grid[axis] == 1 {
                c[axis] + 0.5 * self.size[axis]
            } else {
                c[axis] + self.size[axis] * k as f64 / (self.grid[axis] - 1) as f64
            }
        };
        let mut out = Vec::with_capacity(self.pose_count());
        for ix in 0..self.grid[0] {
            for iy in 0..self.grid[1] {
                for iz in 0..self.grid[2] {
                    let t = Translation3::new(coord(0, ix), coord(1, iy), coord(2, iz));
                    for (o, r) in rots.iter().enumerate() {
                        out.push(GridPose {
                            grid: [ix, iy, iz],
                            orientation: o,
                            pose: Isometry3::from_parts(t, *r),
                        });
                    }
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn region() -> RegionSpec {
        RegionSpec {
            name: "a".into(),
            centre: Some([0.0, 0.3, 0.4]),
            corner: None,
            size: [0.2, 0.2, 0.2],
            grid: [3, 3, 2],
            orientation: OrientationSpec {
                rpy_deg: [0.0, 180.0, 0.0],
                tilt_x_deg: vec![10.0, -10.0],
                tilt_y_deg: vec![10.0, -10.0],
                combine: Combine::Separate,
            },
        }
    }

    #[test]
    fn grid_poses_include_the_faces_and_tilts_combine() {
        let r = region();
        r.validate("regions[0]").unwrap();
        assert_eq!(r.pose_count(), 18 * 5);
        let poses = r.poses();
        assert_eq!(poses.len(), 90);
        let p0 = poses[0].pose.translation.vector;
        let pl = poses[89].pose.translation.vector;
        assert!((p0 - Vector3::new(-0.1, 0.2, 0.3)).norm() < 1e-15);
        assert!((pl - Vector3::new(0.1, 0.4, 0.5)).norm() < 1e-15);
        let mut o = r.orientation.clone();
        o.combine = Combine::Product;
        assert_eq!(o.rotations().len(), 9);
    }

    #[test]
    fn bad_regions_are_named() {
        let mut both = region();
        both.corner = Some([0.0; 3]);
        assert!(matches!(
            both.validate("regions[0]"),
            Err(ActiveError::InvalidScenario { context, .. }) if context == "regions[0]"
        ));
        let mut tilt0 = region();
        tilt0.orientation.tilt_x_deg = vec![0.0];
        assert!(matches!(
            tilt0.validate("regions[0]"),
            Err(ActiveError::InvalidScenario { context, .. }) if context == "regions[0].orientation"
        ));
    }
}
