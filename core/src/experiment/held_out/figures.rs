//! One searcher's figures over a group of the held-out grid's cells (its mean flow time per
//! training seed and its instantiations finished), the oracle's bound over them, and how a table
//! cell writes a spread: what the summary tables (`report`) and the paired ones (`paired`) share.

use crate::summary::Spread;

use super::{Cell, Results};

/// One searcher's figures over a group of cells.
pub(super) struct Figures {
    /// The mean flow time over the group for each training seed's networks (an unfinished
    /// instantiation counted as the cap).
    pub(super) per_seed: Vec<f64>,
    /// Instantiations finished, and played.
    pub(super) finished: (usize, usize),
}

/// `searcher`'s figures over the cells `keep` selects: for each policy index, its rows (or the
/// classical rows that no policy played in).
pub(super) fn figures(results: &Results, searcher: &str, keep: &dyn Fn(&Cell) -> bool) -> Figures {
    let n_policies = results.policies.len();
    let mut per_seed = Vec::with_capacity(n_policies);
    let mut finished = (0, 0);
    for p in 0..n_policies {
        let (mut sum, mut n) = (0.0, 0usize);
        for row in &results.rows {
            let cell = &results.cells[row.cell];
            if row.searcher != searcher || !keep(cell) || row.policy.is_some_and(|q| q != p) {
                continue;
            }
            for t in &row.flow_times {
                sum += f64::from(t.unwrap_or(results.cap));
                n += 1;
            }
            // A row no policy played in counts once, not once per seed.
            if row.policy == Some(p) || p == 0 {
                finished.0 += row.flow_times.iter().flatten().count();
                finished.1 += row.flow_times.len();
            }
        }
        if n > 0 {
            per_seed.push(sum / n as f64);
        }
    }
    Figures { per_seed, finished }
}

/// The oracle's mean bound over the cells `keep` selects.
pub(super) fn oracle(results: &Results, keep: &dyn Fn(&Cell) -> bool) -> Option<f64> {
    let mut seen = vec![false; results.cells.len()];
    let (mut sum, mut n) = (0.0, 0usize);
    for row in &results.rows {
        if seen[row.cell] || !keep(&results.cells[row.cell]) {
            continue;
        }
        seen[row.cell] = true;
        for b in row.oracle.iter().flatten() {
            sum += f64::from(*b);
            n += 1;
        }
    }
    (n > 0).then(|| sum / n as f64)
}

/// The mean over the training seeds of [`Figures::per_seed`].
pub(super) fn mean(f: &Figures) -> f64 {
    f.per_seed.iter().sum::<f64>() / f.per_seed.len().max(1) as f64
}

/// Every set, in the order the cells first name them.
pub(super) fn sets(results: &Results) -> Vec<String> {
    let mut sets: Vec<String> = Vec::new();
    for c in &results.cells {
        if !sets.contains(&c.set) {
            sets.push(c.set.clone());
        }
    }
    sets
}

/// A spread as a table cell: `mean ± std` over several seeds, the mean for one, `-` for none.
pub(super) fn spread_cell(s: Option<&Spread>) -> String {
    match s {
        Some(s) if s.n > 1 => format!("{:.1} ± {:.1}", s.mean, s.std),
        Some(s) => format!("{:.1}", s.mean),
        None => "-".into(),
    }
}
