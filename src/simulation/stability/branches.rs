//! Root-locus branches: modes followed from speed to speed by the similarity of their
//! eigenvectors (the modal assurance criterion), not joined by frequency rank.

use dycurv_multibody::linear::mac;
use faer::c64;

/// Smallest modal assurance criterion ([`mac`]) between the eigenvectors of two consecutive
/// speeds that continues a root-locus branch (see [`follow_branches`]).
pub const MAC_THRESHOLD: f64 = 0.5;

/// One mode's place on the root locus: its branch and how it joined it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BranchLink {
    /// Branch id (0, 1, ... in order of first appearance: by speed, then by the mode's index
    /// in its speed's list).
    pub branch: usize,
    /// The MAC with the mode of the previous speed it continues; `None` when the branch
    /// starts here.
    pub mac: Option<f64>,
}

/// Follows modes from speed to speed by the similarity of their eigenvectors. `speeds[s][i]`
/// is the eigenvector (or the part of it to compare, the same components at every speed) of
/// mode `i` at the `s`-th speed, in order of speed; the result gives every mode its
/// [`BranchLink`], in the same layout.
///
/// Rule: between two consecutive speeds the modal assurance criterion ([`mac`]) of every pair
/// is computed, and pairs are matched one to one greedily, largest MAC first (ties: lower
/// index of the earlier speed, then of the later), a pair only when its MAC is at least
/// `threshold`. A matched mode continues the branch of its partner; an unmatched mode starts a
/// new branch, and a mode left unmatched at the earlier speed ends its branch there. The
/// frequencies do not enter: two modes whose frequencies cross keep their branches.
pub fn follow_branches(speeds: &[Vec<&[c64]>], threshold: f64) -> Vec<Vec<BranchLink>> {
    let mut out: Vec<Vec<BranchLink>> = Vec::with_capacity(speeds.len());
    let mut next = 0;
    for (s, vs) in speeds.iter().enumerate() {
        let mut links: Vec<Option<BranchLink>> = vec![None; vs.len()];
        if s > 0 {
            let prev = &speeds[s - 1];
            let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
            for (i, a) in prev.iter().enumerate() {
                for (j, b) in vs.iter().enumerate() {
                    let m = mac(a, b);
                    if m >= threshold {
                        pairs.push((m, i, j));
                    }
                }
            }
            pairs.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
            let mut used = vec![false; prev.len()];
            for (m, i, j) in pairs {
                if !used[i] && links[j].is_none() {
                    used[i] = true;
                    links[j] = Some(BranchLink {
                        branch: out[s - 1][i].branch,
                        mac: Some(m),
                    });
                }
            }
        }
        let links = links
            .into_iter()
            .map(|l| {
                l.unwrap_or_else(|| {
                    next += 1;
                    BranchLink {
                        branch: next - 1,
                        mac: None,
                    }
                })
            })
            .collect();
        out.push(links);
    }
    out
}
