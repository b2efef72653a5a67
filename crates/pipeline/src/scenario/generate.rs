//! The pipeline's own sections of a scenario file: `[generate]` (how the ground truth is solved),
//! and `[train]`, `[eval]` (carried as tables for the stages that read them).

use serde::{Deserialize, Serialize};
use tomp_optimal::Settings as OptSettings;

/// `[generate]` of a scenario file.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GenerateConfig {
    /// Torque limit scale of the ground truth (backoff: 0.97 = 3 % below the limits).
    pub torque_scale: f64,
    /// Sample period of the stored trajectories, s.
    pub dt: f64,
    /// Queries per chunk (what a kill can lose).
    pub chunk_size: usize,
    /// Which pool points enter the query list: "all", "mi", "entropy" or "random".
    pub subset: String,
    /// Points per region when `subset` is not "all" (default: `[selection] count`).
    pub count: Option<usize>,
    /// Seed of the random subset.
    pub seed: u64,
    /// Also generate region 2 -> region 1 queries.
    pub both_directions: bool,
    /// Base settings of the optimal planner: `"default"` ([`OptSettings::default`], 32
    /// intervals) or `"fine"` ([`OptSettings::fine`], 80 intervals and a weaker jerk regulariser:
    /// within 0.05 % of a 96-interval IPOPT transcription on average against 1.5 %, at about 5x
    /// the CPU time; BENCHMARKS.md). `intervals`, `jerk_penalty` and `jerk_limit` override it.
    pub optimal: OptimalPreset,
    /// Transcription intervals of the optimal planner (default: the preset's).
    pub intervals: Option<usize>,
    /// Weight of the optimal planner's jerk regulariser (default: the preset's).
    pub jerk_penalty: Option<f64>,
    /// Jerk limit of every joint, rad/s^3 (default: the optimal planner's).
    pub jerk_limit: Option<f64>,
    /// Position backoff, rad: the ground truth keeps this far inside every joint's range, so that
    /// a learned trajectory that overshoots the optimum a little still respects the real limits
    /// (the position analogue of the torque backoff).
    pub position_margin: f64,
}

impl Default for GenerateConfig {
    fn default() -> Self {
        Self {
            torque_scale: 1.0,
            dt: 0.004,
            chunk_size: 64,
            subset: "all".into(),
            count: None,
            seed: 0,
            both_directions: false,
            optimal: OptimalPreset::Default,
            intervals: None,
            jerk_penalty: None,
            jerk_limit: None,
            position_margin: 0.025,
        }
    }
}

impl GenerateConfig {
    /// The optimal planner's settings this section asks for (preset, then the overrides), at
    /// `torque_scale`; not validated (see [`super::Loaded::optimal_settings`]).
    pub fn optimal_settings(&self, torque_scale: f64) -> OptSettings {
        let base = match self.optimal {
            OptimalPreset::Default => OptSettings::default(),
            OptimalPreset::Fine => OptSettings::fine(),
        };
        let mut s = OptSettings {
            torque_scale,
            ..base
        };
        if let Some(n) = self.intervals {
            s.intervals = n;
        }
        if let Some(w) = self.jerk_penalty {
            s.jerk_penalty = w;
        }
        if let Some(j) = self.jerk_limit {
            s.jerk_limit = j;
        }
        s
    }
}

/// Base settings of the optimal planner named in `[generate] optimal`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OptimalPreset {
    /// [`OptSettings::default`].
    #[default]
    Default,
    /// [`OptSettings::fine`].
    Fine,
}

/// The pipeline's sections of a scenario file ([`super::Scenario`] holds the others).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct PipelineFile {
    /// `[generate]`.
    #[serde(default)]
    pub generate: GenerateConfig,
    /// `[train]` (interpreted by `tomp train`).
    #[serde(default)]
    pub train: toml::Table,
    /// `[eval]` (interpreted by `tomp eval`).
    #[serde(default)]
    pub eval: toml::Table,
}

#[cfg(test)]
mod tests {
    use super::{OptSettings, PipelineFile};

    #[test]
    fn the_generate_section_picks_a_preset_and_overrides_it() {
        let parse = |t: &str| toml::from_str::<PipelineFile>(t);
        let default = parse("[generate]\n")
            .unwrap()
            .generate
            .optimal_settings(0.97);
        assert_eq!(default.intervals, OptSettings::default().intervals);
        assert_eq!(default.torque_scale, 0.97);
        let fine = parse("[generate]\noptimal = \"fine\"\n").unwrap();
        let s = fine.generate.optimal_settings(1.0);
        let f = OptSettings::fine();
        assert_eq!((s.intervals, s.jerk_penalty), (f.intervals, f.jerk_penalty));
        assert_ne!(s.intervals, default.intervals);
        let over = parse("[generate]\noptimal = \"fine\"\nintervals = 64\njerk_penalty = 1e-6\n")
            .unwrap()
            .generate
            .optimal_settings(1.0);
        assert_eq!((over.intervals, over.jerk_penalty), (64, 1e-6));
        assert_eq!(over.max_iterations, f.max_iterations);
        // An unknown preset is an error that names it.
        let err = parse("[generate]\noptimal = \"coarse\"\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("coarse"), "{err}");
    }
}
