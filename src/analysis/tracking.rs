//! Following modes through a parameter sweep (docs/analysis.md §2.2): the
//! modes of consecutive steps are paired by the modal assurance criterion
//! (MAC) of their shapes, so that a mode keeps its identity where its
//! frequency crosses another's.

use super::modes::ModalAnalysis;
use nalgebra::{Complex, DVector};

/// Modes paired below this MAC are not the same mode: a new track starts.
/// (Two unrelated shapes of a well-separated system have MAC near 0; one
/// mode between close steps has MAC near 1.)
pub const MAC_SAME_MODE: f64 = 0.5;

/// One mode followed across the steps of a sweep.
#[derive(Debug, Clone)]
pub struct Track {
    /// Label: the dominant coordinate of the mode where it first appears.
    pub label: String,
    /// Index into `ModalAnalysis::modes` at each step (`None` where the
    /// mode is absent, e.g. it became aperiodic or did not yet exist).
    pub at_step: Vec<Option<usize>>,
}

impl Track {
    /// The track's frequency at each step [Hz] (`None` where absent).
    pub fn frequencies(&self, steps: &[ModalAnalysis]) -> Vec<Option<f64>> {
        self.at_step
            .iter()
            .zip(steps)
            .map(|(k, a)| k.map(|k| a.modes[k].frequency_hz))
            .collect()
    }
}

/// The modal assurance criterion `|aᴴ b|² / (|a|² |b|²)` of two complex
/// shapes: 1 for the same shape up to a complex factor, 0 for orthogonal.
pub fn mac(a: &DVector<Complex<f64>>, b: &DVector<Complex<f64>>) -> f64 {
    let ab = a.dotc(b).norm_sqr();
    let aa = a.norm_squared();
    let bb = b.norm_squared();
    if aa == 0.0 || bb == 0.0 {
        return 0.0;
    }
    ab / (aa * bb)
}

/// Tracks every mode of the sweep: at each step, the pairs (live track,
/// mode) are taken in decreasing MAC against the track's shape at its last
/// step, each track and mode at most once and only above
/// [`MAC_SAME_MODE`]; modes left over start new tracks. Tracks are ordered
/// by their frequency where they first appear.
pub fn track_modes(steps: &[ModalAnalysis]) -> Vec<Track> {
    let mut tracks: Vec<Track> = Vec::new();
    // Per track: the shape at its last step.
    let mut last: Vec<DVector<Complex<f64>>> = Vec::new();
    for (s, a) in steps.iter().enumerate() {
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        for (t, shape) in last.iter().enumerate() {
            if tracks[t].at_step[s - 1].is_none() {
                continue;
            }
            for (k, m) in a.modes.iter().enumerate() {
                let v = mac(shape, &m.shape);
                if v >= MAC_SAME_MODE {
                    pairs.push((v, t, k));
                }
            }
        }
        pairs.sort_by(|p, q| q.0.total_cmp(&p.0));
        let mut taken_track = vec![false; tracks.len()];
        let mut taken_mode = vec![false; a.modes.len()];
        for t in &mut tracks {
            t.at_step.push(None);
        }
        for (_, t, k) in pairs {
            if !taken_track[t] && !taken_mode[k] {
                taken_track[t] = true;
                taken_mode[k] = true;
                tracks[t].at_step[s] = Some(k);
                last[t] = a.modes[k].shape.clone();
            }
        }
        for (k, m) in a.modes.iter().enumerate() {
            if taken_mode[k] {
                continue;
            }
            let mut at_step = vec![None; s + 1];
            at_step[s] = Some(k);
            let label = m.dominant.first().map(|d| d.0.clone()).unwrap_or_default();
            tracks.push(Track { label, at_step });
            last.push(m.shape.clone());
        }
    }
    let first_frequency = |t: &Track| {
        t.frequencies(steps)
            .into_iter()
            .flatten()
            .next()
            .unwrap_or(f64::INFINITY)
    };
    tracks.sort_by(|p, q| first_frequency(p).total_cmp(&first_frequency(q)));
    tracks
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::modes::quadratic_modes;
    use nalgebra::DMatrix;

    /// Two uncoupled oscillators whose frequencies cross as one stiffness
    /// grows: sorted by frequency the ranks swap at the crossing, tracked by
    /// MAC each keeps its coordinate (shape) and its monotone frequency.
    #[test]
    fn crossing_modes_keep_their_identity() {
        let labels = vec!["a".to_string(), "b".to_string()];
        let m = DMatrix::<f64>::identity(2, 2);
        let c = DMatrix::<f64>::zeros(2, 2);
        let steps: Vec<ModalAnalysis> = (0..7)
            .map(|i| {
                let ka = 1.0 + i as f64; // 1 … 7, crosses kb = 4.5
                let k = DMatrix::from_row_slice(2, 2, &[ka, 0.0, 0.0, 4.5]);
                quadratic_modes(&m, &c, &k, &labels).unwrap()
            })
            .collect();
        let tracks = track_modes(&steps);
        assert_eq!(tracks.len(), 2);
        assert_eq!(tracks[0].label, "a");
        assert_eq!(tracks[1].label, "b");
        let fa: Vec<f64> = tracks[0]
            .frequencies(&steps)
            .into_iter()
            .flatten()
            .collect();
        let fb: Vec<f64> = tracks[1]
            .frequencies(&steps)
            .into_iter()
            .flatten()
            .collect();
        assert_eq!((fa.len(), fb.len()), (7, 7));
        assert!(fa.windows(2).all(|w| w[1] > w[0]), "{fa:?}");
        assert!(fb.windows(2).all(|w| (w[1] - w[0]).abs() < 1e-12), "{fb:?}");
        // By rank the first line would jump from a to b at the crossing.
        assert!(steps[6].modes[0].dominant[0].0 == "b");
    }
}
