//! Kickstarting the shared searcher from a planner: a teacher (a classical searcher such as
//! frontier) labels every searcher step with the move it would make there, plays a share of the
//! early episodes itself, and the searcher's policy step imitates its labels with a weight that
//! falls to zero (Schmitt et al. 2018's kickstarting, with DAgger's labels on the learner's own
//! states). The critic learns from every transition either way: SAC is off-policy.
//!
//! The shared adversary can be kickstarted the same way, by the shadowing adversary: it labels
//! every adversary step with the move that follows the nearest searcher, and the adversary's policy
//! step imitates it beside its own reward (Eq. 6). With the way to the nearest searcher in its
//! observation and the labels weighing 20, the adversary plays shadow's move
//! (`results/adversary-pursuit/`); without either, it did not (`results/adversary-kick/`).
//!
//! Steps where the teacher's knowledge can be false (episodes whose adversaries falsify) carry no
//! label unless `falsified` says so: a planner that believes the lies may not be worth imitating
//! there, and then the reward alone teaches what to do.

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// How a teacher kickstarts the shared searcher or the shared adversary; the manifest records it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Kickstart {
    /// The planner that teaches: `frontier`, `nearest` or `nearest-trusting`.
    pub teacher: String,
    /// The imitation weight at the first update.
    pub weight: f64,
    /// Environment steps over which the weight falls linearly to 0.
    pub decay_steps: u64,
    /// Environment steps over which the share of new episodes the teacher plays falls linearly
    /// from 1 to 0 (0: the learner plays every episode).
    pub play_steps: u64,
    /// Whether steps of episodes whose adversaries falsify are labelled too.
    #[serde(default)]
    pub falsified: bool,
}

/// The planners a searcher's teacher can be.
pub const TEACHERS: [&str; 4] = ["frontier", "lure", "nearest", "nearest-trusting"];

/// The planners an adversary's teacher can be.
pub const ADVERSARY_TEACHERS: [&str; 2] = ["shadow", "trap"];

/// The label of a step the teacher did not label.
pub const UNLABELLED: u8 = u8::MAX;

impl Kickstart {
    /// Refuses an unknown searcher's teacher or a weight that is negative or not finite.
    pub fn validate(&self) -> Result<()> {
        self.validate_among(&TEACHERS, "teacher")
    }

    /// [`Kickstart::validate`] for an adversary's teacher.
    pub fn validate_adversary(&self) -> Result<()> {
        self.validate_among(&ADVERSARY_TEACHERS, "adversary teacher")
    }

    fn validate_among(&self, teachers: &[&str], field: &'static str) -> Result<()> {
        if !teachers.contains(&self.teacher.as_str()) {
            return Err(Error::Config {
                field,
                reason: format!("unknown teacher {:?}; one of {}", self.teacher, teachers.join(", ")),
            });
        }
        if !self.weight.is_finite() || self.weight < 0.0 {
            return Err(Error::Config {
                field: "imitation weight",
                reason: format!("must be a finite number of at least 0, got {}", self.weight),
            });
        }
        Ok(())
    }

    /// The imitation weight after `step` environment steps.
    pub fn weight_at(&self, step: u64) -> f64 {
        self.weight * falling(step, self.decay_steps)
    }

    /// The probability that an episode starting after `step` environment steps is the teacher's.
    pub fn plays_at(&self, step: u64) -> f64 {
        falling(step, self.play_steps)
    }
}

/// `1 - step / over`, clamped to `[0, 1]`; 0 when `over` is 0.
fn falling(step: u64, over: u64) -> f64 {
    if over == 0 { 0.0 } else { (1.0 - step as f64 / over as f64).max(0.0) }
}

/// The teacher's label of every transition in a replay ring of the same capacity, pushed in the
/// same order, so ring position `i` of the buffer and of the labels are the same transition.
#[derive(Debug, Clone)]
pub struct Labels {
    labels: Vec<u8>,
    next: usize,
}

impl Labels {
    /// An empty ring of `capacity` labels.
    pub fn new(capacity: usize) -> Self {
        Self { labels: vec![UNLABELLED; capacity], next: 0 }
    }

    /// Appends the label of the transition the buffer just stored.
    pub fn push(&mut self, label: u8) {
        self.labels[self.next] = label;
        self.next = (self.next + 1) % self.labels.len();
    }

    /// The labels at ring positions `idx`, as [`crate::sac::Imitation`] takes them.
    pub fn gather(&self, idx: &[usize]) -> Vec<u32> {
        idx.iter().map(|&i| u32::from(self.labels[i])).collect()
    }

    /// The ring as bytes: the next position (8 bytes, little-endian), then one byte per label.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = (self.next as u64).to_le_bytes().to_vec();
        out.extend_from_slice(&self.labels);
        out
    }

    /// A ring of `capacity` labels from [`Labels::to_bytes`]'s bytes.
    pub fn from_bytes(bytes: &[u8], capacity: usize) -> Result<Self> {
        let bad = |why: &str| Error::Weights(format!("teacher labels: {why}"));
        let (next, labels) = bytes.split_at_checked(8).ok_or_else(|| bad("shorter than its header"))?;
        let next = u64::from_le_bytes(next.try_into().map_err(|_| bad("no header"))?) as usize;
        if labels.len() != capacity || next >= capacity.max(1) {
            return Err(bad(&format!("{} labels at position {next}, but the buffer holds {capacity}", labels.len())));
        }
        Ok(Self { labels: labels.to_vec(), next })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_weight_and_the_teachers_share_fall_linearly_to_zero() {
        let k =
            Kickstart { teacher: "frontier".into(), weight: 2.0, decay_steps: 100, play_steps: 50, falsified: false };
        k.validate().unwrap();
        assert_eq!((k.weight_at(0), k.weight_at(50), k.weight_at(100), k.weight_at(1000)), (2.0, 1.0, 0.0, 0.0));
        assert_eq!((k.plays_at(0), k.plays_at(25), k.plays_at(50)), (1.0, 0.5, 0.0));
        let never = Kickstart { play_steps: 0, ..k.clone() };
        assert_eq!(never.plays_at(0), 0.0);
        let err = Kickstart { teacher: "shadow".into(), ..k.clone() }.validate().unwrap_err().to_string();
        assert!(err.contains("shadow") && err.contains("frontier"), "{err}");
        Kickstart { teacher: "shadow".into(), ..k.clone() }.validate_adversary().unwrap();
        let err = k.validate_adversary().unwrap_err().to_string();
        assert!(err.contains("adversary teacher") && err.contains("shadow"), "{err}");
        assert!(Kickstart { weight: -1.0, ..k.clone() }.validate().is_err());
        assert!(Kickstart { weight: f64::NAN, ..k }.validate().is_err());
    }

    #[test]
    fn labels_stay_aligned_with_the_ring_they_shadow() {
        let mut labels = Labels::new(3);
        for l in [1, 2, 3, 0] {
            labels.push(l);
        }
        // The fourth push overwrote position 0, as a full ring of 3 does.
        assert_eq!(labels.gather(&[0, 1, 2, 0]), vec![0, 2, 3, 0]);
        assert_eq!(Labels::new(2).gather(&[1]), vec![u32::from(UNLABELLED)]);
        let back = Labels::from_bytes(&labels.to_bytes(), 3).unwrap();
        assert_eq!((back.labels, back.next), (labels.labels.clone(), labels.next));
        assert!(Labels::from_bytes(&labels.to_bytes(), 4).is_err(), "another capacity");
        assert!(Labels::from_bytes(&[1, 2], 3).is_err(), "no header");
    }
}
