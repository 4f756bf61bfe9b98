//! The stiffness clusters (paper §IV-D): k-means with k = 2 over log10 of the Young's modulus
//! of every produce class of the object database, with the deterministic initialisation
//! "centroids at the minimum and the maximum". It owns the clustering only; it reads the
//! database and never the world (a vegetable individual's drawn stiffness is not the robot's
//! knowledge, its class is).

use lfd_core::event::ClustersAssigned;
use lfd_core::scenario::{ObjectDatabase, ObjectKind};

/// Upper bound on the k-means iterations (1-D k-means with ordered centroids converges in far
/// fewer; the bound only keeps the loop finite).
pub const MAX_ITERATIONS: u32 = 100;

/// The points of the clustering: (class name, log10(E / Pa)) for every produce class with a
/// Young's modulus, in the database's (name) order.
pub fn produce_points(db: &ObjectDatabase) -> Vec<(String, f64)> {
    db.classes
        .iter()
        .filter(|(_, c)| c.kind == ObjectKind::Produce)
        .filter_map(|(name, c)| {
            c.youngs_modulus_pa
                .filter(|e| *e > 0.0 && e.is_finite())
                .map(|e| (name.clone(), libm::log10(e)))
        })
        .collect()
}

/// k-means over 1-D points, `k` = 2 with centroids initialised at the minimum and the maximum
/// (fewer than two distinct values: one cluster). A point equidistant from both centroids goes
/// to the lower one. Returns the ascending centroids, each point's cluster, and the iterations.
pub fn kmeans_1d(xs: &[f64]) -> (Vec<f64>, Vec<u8>, u32) {
    let Some(min) = xs.iter().copied().reduce(f64::min) else {
        return (Vec::new(), Vec::new(), 0);
    };
    let max = xs.iter().copied().fold(min, f64::max);
    if max <= min {
        return (vec![min], vec![0; xs.len()], 0);
    }
    let mut c = [min, max];
    let mut assign: Vec<u8> = vec![u8::MAX; xs.len()];
    let mut iterations = 0;
    while iterations < MAX_ITERATIONS {
        iterations += 1;
        let next: Vec<u8> = xs
            .iter()
            .map(|x| u8::from((x - c[0]).abs() > (x - c[1]).abs()))
            .collect();
        let changed = next != assign;
        assign = next;
        for (k, ck) in c.iter_mut().enumerate() {
            let (sum, n) = xs
                .iter()
                .zip(&assign)
                .filter(|(_, a)| **a as usize == k)
                .fold((0.0, 0u32), |(s, n), (x, _)| (s + x, n + 1));
            // Never empty: with c0 ≤ c1 the minimum stays with c0 and the maximum with c1.
            if n > 0 {
                *ck = sum / f64::from(n);
            }
        }
        if !changed {
            break;
        }
    }
    (c.to_vec(), assign, iterations)
}

/// The `ClustersAssigned` fact for a database; `state_labels` is the Q-learning state space (the
/// task class's states). None when the database has no produce class with a Young's modulus.
pub fn assign_clusters(db: &ObjectDatabase, state_labels: Vec<String>) -> Option<ClustersAssigned> {
    let points = produce_points(db);
    if points.is_empty() || state_labels.is_empty() {
        return None;
    }
    let xs: Vec<f64> = points.iter().map(|(_, x)| *x).collect();
    let (centroids, assign, iterations) = kmeans_1d(&xs);
    Some(ClustersAssigned {
        centroids_log10_pa: centroids,
        assignments: points.into_iter().map(|(n, _)| n).zip(assign).collect(),
        state_labels,
        iterations,
    })
}

/// The cluster of a produce class.
pub fn cluster_of(clusters: &ClustersAssigned, class: &str) -> Option<u8> {
    clusters
        .assignments
        .iter()
        .find(|(n, _)| n == class)
        .map(|(_, c)| *c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_groups_split_and_converge() {
        let xs = [5.6, 5.7, 6.3, 6.4, 6.5];
        let (c, a, it) = kmeans_1d(&xs);
        assert_eq!(a, vec![0, 0, 1, 1, 1]);
        assert!(
            (c[0] - 5.65).abs() < 1e-12 && (c[1] - 6.4).abs() < 1e-12,
            "{c:?}"
        );
        assert!((1..MAX_ITERATIONS).contains(&it));
    }

    #[test]
    fn one_distinct_value_is_one_cluster() {
        let (c, a, _) = kmeans_1d(&[6.0, 6.0]);
        assert_eq!(c, vec![6.0]);
        assert_eq!(a, vec![0, 0]);
        assert_eq!(kmeans_1d(&[]).0, Vec::<f64>::new());
    }

    #[test]
    fn initialisation_at_the_extremes_is_deterministic() {
        // A middle point equidistant from min and max goes to the lower cluster first.
        let (_, a, _) = kmeans_1d(&[1.0, 2.0, 3.0]);
        assert_eq!(a[0], 0);
        assert_eq!(a[2], 1);
    }
}
