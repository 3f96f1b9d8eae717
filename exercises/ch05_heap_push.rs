//! Exercise ch05-heap-push (chapter 5): the k nearest: a bounded max-heap.
//!
//! Write the function below, then `cargo run --release -- grade ch05-heap-push`; `cargo run --release -- hint ch05-heap-push`
//! gives a hint, `… render SCENE --algo pm --student ch05-heap-push` renders with your code, and
//! `… exercises reset ch05-heap-push` puts this stub back.

/// Insert (`d2`, `item`) into the bounded max-heap `heap` of at most `k` candidates, the farthest
/// (largest d²) at `heap[0]`, each parent at least as far as its children (children of i at
/// 2i + 1 and 2i + 2). While it holds fewer than k, add the candidate and sift it up; once it is
/// full (the caller pushes only candidates nearer than `heap[0]`), put the new one at the top in
/// place of the farthest and sift it down. The search then shrinks its radius to `heap[0]`.
///
/// The lecture's formula: a binary max-heap on d² of size ≤ k (Jensen 2001, §6.3.2, `locate_photons`)
#[allow(unused_variables)]
#[allow(clippy::ptr_arg)] // it grows
pub fn heap_push<T: Copy>(heap: &mut Vec<(f32, T)>, k: usize, d2: f32, item: T) {
    todo!("exercise ch05-heap-push: write this function")
}
