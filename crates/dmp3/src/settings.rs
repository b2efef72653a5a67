//! Plain settings structs with documented defaults and `validate()`.

use serde::{Deserialize, Serialize};

use crate::Error;

/// How the phase variable \(x\) of the shared canonical system decays over the normalised time
/// \(s = t / (\tau T) \in [0, 1]\).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Phase {
    /// \(x = 1 - s\): the authors' code default; centres \(c_i = 1 - s_i\). Default.
    Linear,
    /// \(x = e^{-a s}\) (the paper's eq. 5d); centres \(c_i = e^{-a s_i}\).
    Exponential {
        /// Decay \(a\) over the whole motion (dimensionless, > 0); \(x(T) = e^{-a}\).
        decay: f64,
    },
}

/// What the gains and the forcing term are measured against.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum TimeScale {
    /// Gains act on the normalised time \(s = t/(\tau T)\): the triple pole sits at \(-p/(\tau T)\),
    /// so the weights describe the shape of the motion independently of its duration. Default.
    Duration,
    /// Gains in 1/s as in the paper's eq. 5 read literally: the pole sits at \(-p/\tau\) whatever
    /// the duration (the weights then carry the forcing in rad/s³).
    Seconds,
}

/// Where the \(M\) basis centres sit along the normalised time \(s\) (the same for every motion,
/// so weight \(i\) always means the same part of a motion).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Centres {
    /// \(s_i = i/(M-1)\) (what settings serialised without this field mean).
    Uniform,
    /// \(s_i = u_i - \beta \sin(2\pi u_i)/(2\pi)\), \(u_i = i/(M-1)\): denser near both ends (local
    /// spacing \((1 - \beta\cos 2\pi u)\,\Delta u\), ratio \((1+\beta)/(1-\beta)\) between the middle and
    /// the ends), where every rest-to-rest motion has its first and last acceleration ramps.
    /// Default with \(\beta = 0.3\) (crate docs: measured on real time-optimal trajectories).
    Clustered {
        /// \(\beta \in [0, 1)\) (dimensionless; 0 is uniform).
        strength: f64,
    },
}

/// How the decoder fit scales its position, velocity and acceleration rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum RowScale {
    /// Rows in normalised-time units (\(e\), \(T\dot q\), \(T^2\ddot q\)) times the row weights.
    /// Default.
    #[default]
    Absolute,
    /// Each kind of row additionally divided by its peak over the motion (all joints and samples),
    /// so the row weights compare relative errors whatever the duration and amplitude.
    Peak,
}

/// Which fit `encode` uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FitMethod {
    /// The paper's eq. 9: forcing target per sample, ridge least squares over all samples.
    Pointwise,
    /// Locally weighted regression (one weighted scalar fit per basis function, Ijspeert 2013).
    Lwr,
    /// Least squares on the RK4-decoded positions, velocities and accelerations (the decode is
    /// affine in the weights). Default.
    Decoder,
}

/// Settings of the fit used by `Dmp::encode`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FitSettings {
    /// Fit method. Default [`FitMethod::Decoder`].
    pub method: FitMethod,
    /// Relative ridge \(\lambda\): the normal matrix gets \(\lambda \cdot \mathrm{mean\,diag}\) added
    /// (dimensionless, \(\ge 0\)). Default `1e-9`.
    pub ridge: f64,
    /// Weight of the position rows of the decoder fit (dimensionless, \(\ge 0\)). Default 1.
    pub weight_position: f64,
    /// Weight of the velocity rows; velocities are measured in rad per unit of normalised time,
    /// \(T\dot q\) (dimensionless, \(\ge 0\)). Default 1.
    pub weight_velocity: f64,
    /// Weight of the acceleration rows, accelerations measured as \(T^2 \ddot q\)
    /// (dimensionless, \(\ge 0\)). Default 0.01 (accelerations in these units are 10-100x the
    /// positions; 0.01 cut the position error 5x at an unchanged acceleration error, see the
    /// crate docs).
    pub weight_acceleration: f64,
    /// Enforce the decoded end state at \(t = T\) exactly (position = goal, velocity = acceleration
    /// = 0) as an equality constraint of the fit. Default `true`.
    pub exact_end_state: bool,
    /// Decoder fit only: iterations of Lawson's reweighting of the acceleration rows towards the
    /// smallest *maximum* acceleration error (0 = plain least squares; each iteration refits
    /// every joint with its own normal matrix). Default 0.
    pub minimax_iterations: usize,
    /// Scaling of the decoder-fit rows. Default [`RowScale::Absolute`].
    #[serde(default)]
    pub row_scale: RowScale,
}

impl Default for FitSettings {
    fn default() -> Self {
        Self {
            method: FitMethod::Decoder,
            ridge: 1e-9,
            weight_position: 1.0,
            weight_velocity: 1.0,
            weight_acceleration: 0.01,
            exact_end_state: true,
            minimax_iterations: 0,
            row_scale: RowScale::Absolute,
        }
    }
}

/// Settings of a DMP³ codec. Plain data; check with [`Settings::validate`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// Number of basis functions per joint, \(M\) (\(\ge 2\)). Default 30.
    pub n_basis: usize,
    /// Pole magnitude \(p\): \(\alpha_1 = 3p, \alpha_2 = p, \alpha_3 = p/3\) (triple pole at
    /// \(-p/\tau\) in the chosen time scale; > 0). Default 11.
    pub p: f64,
    /// Phase variant. Default [`Phase::Linear`].
    pub phase: Phase,
    /// Width factor \(h\) (> 0): basis \(i\) is \(\approx e^{-h (s - s_i)^2 / \Delta s_i^2}\) in
    /// normalised time, with \(\Delta s_i\) the local centre spacing (\(1/(M-1)\) for uniform
    /// centres); larger is narrower. Default 1.
    pub width: f64,
    /// Placement of the basis centres. Default [`Centres::Clustered`] with strength 0.3;
    /// settings serialised before this field existed deserialise as [`Centres::Uniform`].
    #[serde(default = "uniform_centres")]
    pub centres: Centres,
    /// Multiply the forcing by the spatial factor \(g - y_{init}\) (paper's eq. 5e). Default `false`.
    pub spatial_factor: bool,
    /// Floor of \(|g - y_{init}|\) used in the spatial factor, so a joint with start ≈ goal keeps
    /// finite weights (rad, > 0). Default 0.01.
    pub spatial_floor: f64,
    /// Multiply the forcing by the phase \(x\) (paper's eq. 5e). Default `false`.
    pub phase_factor: bool,
    /// Time scale of the gains. Default [`TimeScale::Duration`].
    pub time_scale: TimeScale,
    /// RK4 steps over the motion (\(0 \le s \le 1\)); the decoder integrates on this fixed grid in
    /// normalised time and interpolates any output rate (\(\ge M\)). Default 256.
    pub rk4_steps: usize,
    /// Fit used by `encode`.
    pub fit: FitSettings,
}

fn uniform_centres() -> Centres {
    Centres::Uniform
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            n_basis: 30,
            p: 11.0,
            phase: Phase::Linear,
            width: 1.0,
            centres: Centres::Clustered { strength: 0.3 },
            spatial_factor: false,
            spatial_floor: 0.01,
            phase_factor: false,
            time_scale: TimeScale::Duration,
            rk4_steps: 256,
            fit: FitSettings::default(),
        }
    }
}

fn bad(name: &'static str, value: f64, reason: &'static str) -> Error {
    Error::InvalidSetting {
        name,
        value,
        reason,
    }
}

fn nonneg(name: &'static str, v: f64) -> Result<(), Error> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(bad(name, v, "must be finite and >= 0"))
    }
}

impl FitSettings {
    /// Rejects negative or non-finite ridge and row weights, and an all-zero row weighting.
    pub fn validate(&self) -> Result<(), Error> {
        nonneg("fit.ridge", self.ridge)?;
        nonneg("fit.weight_position", self.weight_position)?;
        nonneg("fit.weight_velocity", self.weight_velocity)?;
        nonneg("fit.weight_acceleration", self.weight_acceleration)?;
        if self.method == FitMethod::Decoder
            && self.weight_position + self.weight_velocity + self.weight_acceleration == 0.0
        {
            return Err(bad(
                "fit.weight_position",
                0.0,
                "at least one row weight of the decoder fit must be > 0",
            ));
        }
        Ok(())
    }
}

impl Settings {
    /// Rejects nonsense before any work starts.
    pub fn validate(&self) -> Result<(), Error> {
        if self.n_basis < 2 || self.n_basis > 10_000 {
            return Err(bad("n_basis", self.n_basis as f64, "must be in 2..=10000"));
        }
        if !(self.p.is_finite() && self.p > 0.0) {
            return Err(bad("p", self.p, "must be finite and > 0"));
        }
        if let Phase::Exponential { decay } = self.phase
            && !(decay.is_finite() && decay > 0.0 && decay <= 50.0)
        {
            return Err(bad("phase.decay", decay, "must be in (0, 50]"));
        }
        if !(self.width.is_finite() && self.width > 0.0) {
            return Err(bad("width", self.width, "must be finite and > 0"));
        }
        if let Centres::Clustered { strength } = self.centres
            && !(strength.is_finite() && (0.0..1.0).contains(&strength))
        {
            return Err(bad("centres.strength", strength, "must be in [0, 1)"));
        }
        if !(self.spatial_floor.is_finite() && self.spatial_floor > 0.0) {
            return Err(bad(
                "spatial_floor",
                self.spatial_floor,
                "must be finite and > 0",
            ));
        }
        if self.rk4_steps < self.n_basis || self.rk4_steps > 1_000_000 {
            return Err(bad(
                "rk4_steps",
                self.rk4_steps as f64,
                "must be in n_basis..=1000000",
            ));
        }
        self.fit.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_nonsense_is_rejected() {
        assert!(Settings::default().validate().is_ok());
        let mut s = Settings {
            n_basis: 1,
            ..Settings::default()
        };
        assert!(matches!(
            s.validate(),
            Err(Error::InvalidSetting {
                name: "n_basis",
                ..
            })
        ));
        s.n_basis = 30;
        s.p = f64::NAN;
        assert!(matches!(
            s.validate(),
            Err(Error::InvalidSetting { name: "p", .. })
        ));
        s.p = 11.0;
        s.phase = Phase::Exponential { decay: -1.0 };
        assert!(s.validate().is_err());
        s.phase = Phase::Linear;
        s.rk4_steps = 10;
        assert!(s.validate().is_err());
        s.rk4_steps = 256;
        s.fit.ridge = -1.0;
        assert!(matches!(
            s.validate(),
            Err(Error::InvalidSetting {
                name: "fit.ridge",
                ..
            })
        ));
    }

    #[test]
    fn centre_strength_is_checked_and_old_settings_mean_uniform_centres() {
        for bad_strength in [1.0, -0.1, f64::NAN] {
            let s = Settings {
                centres: Centres::Clustered {
                    strength: bad_strength,
                },
                ..Settings::default()
            };
            assert!(matches!(
                s.validate(),
                Err(Error::InvalidSetting {
                    name: "centres.strength",
                    ..
                })
            ));
        }
        // Settings serialised before the `centres` / `row_scale` fields existed.
        let mut v = serde_json::to_value(Settings::default()).unwrap();
        v.as_object_mut().unwrap().remove("centres");
        v["fit"].as_object_mut().unwrap().remove("row_scale");
        let old: Settings = serde_json::from_value(v).unwrap();
        assert_eq!(old.centres, Centres::Uniform);
        assert_eq!(old.fit.row_scale, RowScale::Absolute);
        assert_eq!(
            Settings::default().centres,
            Centres::Clustered { strength: 0.3 }
        );
    }

    #[test]
    fn settings_serde_round_trip() {
        let s = Settings {
            phase: Phase::Exponential { decay: 3.0 },
            ..Settings::default()
        };
        let j = serde_json::to_string(&s).unwrap();
        let back: Settings = serde_json::from_str(&j).unwrap();
        assert_eq!(s, back);
    }
}
