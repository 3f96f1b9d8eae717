//! Exercise ch05-left-subtree (chapter 5): the median's place in a left-balanced kd-tree.
//!
//! Write the function below, then `cargo run --release -- grade ch05-left-subtree`; `cargo run --release -- hint ch05-left-subtree`
//! gives a hint, `… render SCENE --algo pm --student ch05-left-subtree` renders with your code, and
//! `… exercises reset ch05-left-subtree` puts this stub back.

/// The number of nodes in the left subtree of a left-balanced binary tree of `n` nodes: every
/// level full except the last, which is filled from the left. The kd-tree build puts the median
/// photon at this position of the photons it splits, so that the tree can be stored as a heap
/// (node i's children at 2i and 2i + 1) without pointers.
///
/// The lecture's formula: with h = ⌊log₂ n⌋ levels below the root and L = n − (2^h − 1) nodes on the last: left = (2^(h−1) − 1) + min(L, 2^(h−1)) (Jensen 2001, §6.3)
#[allow(unused_variables)]
pub fn left_subtree_size(n: usize) -> usize {
    todo!("exercise ch05-left-subtree: write this function")
}
