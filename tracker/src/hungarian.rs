//! Minimum-cost assignment (Kuhn-Munkres with potentials, O(n^2 m)) on a rectangular cost matrix.

/// For each row, the column it is assigned to (`None` when there are more rows than columns and it is left
/// out), minimising the total cost. `cost[r][c]` must be finite.
pub fn assign(cost: &[Vec<f64>]) -> Vec<Option<usize>> {
    let rows = cost.len();
    let cols = cost.first().map_or(0, Vec::len);
    if rows == 0 || cols == 0 {
        return vec![None; rows];
    }
    // The algorithm wants rows <= cols: transpose otherwise.
    if rows > cols {
        let t: Vec<Vec<f64>> = (0..cols).map(|c| (0..rows).map(|r| cost[r][c]).collect()).collect();
        let by_col = assign(&t);
        let mut out = vec![None; rows];
        for (c, r) in by_col.iter().enumerate() {
            if let Some(r) = r {
                out[*r] = Some(c);
            }
        }
        return out;
    }
    let (n, m) = (rows, cols);
    let inf = f64::INFINITY;
    // 1-based potentials u (rows), v (columns); p[j] = row matched to column j (0 = none).
    let mut u = vec![0.0; n + 1];
    let mut v = vec![0.0; m + 1];
    let mut p = vec![0usize; m + 1];
    let mut way = vec![0usize; m + 1];
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0;
        let mut minv = vec![inf; m + 1];
        let mut used = vec![false; m + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = inf;
            let mut j1 = 0;
            for j in 1..=m {
                if !used[j] {
                    let cur = cost[i0 - 1][j - 1] - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=m {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut out = vec![None; n];
    for j in 1..=m {
        if p[j] != 0 {
            out[p[j] - 1] = Some(j - 1);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn total(cost: &[Vec<f64>], a: &[Option<usize>]) -> f64 {
        a.iter().enumerate().filter_map(|(r, c)| c.map(|c| cost[r][c])).sum()
    }

    /// Every assignment of a small matrix, by brute force.
    fn best(cost: &[Vec<f64>]) -> f64 {
        fn rec(cost: &[Vec<f64>], r: usize, used: &mut Vec<bool>, k: usize) -> f64 {
            if r == cost.len() || k == 0 {
                return 0.0;
            }
            let mut b = f64::INFINITY;
            // Rows may stay unassigned only when there are more rows than columns.
            let spare = cost.len() - r > k;
            if spare {
                b = rec(cost, r + 1, used, k);
            }
            for c in 0..used.len() {
                if !used[c] {
                    used[c] = true;
                    b = b.min(cost[r][c] + rec(cost, r + 1, used, k - 1));
                    used[c] = false;
                }
            }
            b
        }
        let cols = cost[0].len();
        rec(cost, 0, &mut vec![false; cols], cost.len().min(cols))
    }

    #[test]
    fn a_hand_case_takes_the_cheaper_crossing() {
        // Greedy would take (0,0) = 1 and then (1,1) = 10; the optimum is 2 + 3.
        let cost = vec![vec![1.0, 2.0], vec![3.0, 10.0]];
        assert_eq!(assign(&cost), vec![Some(1), Some(0)]);
    }

    #[test]
    fn rectangular_matrices_match_brute_force() {
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 33) as f64 / (1u64 << 31) as f64
        };
        for (rows, cols) in [(3, 3), (2, 5), (5, 2), (4, 6), (6, 4), (1, 1)] {
            for _ in 0..20 {
                let cost: Vec<Vec<f64>> = (0..rows).map(|_| (0..cols).map(|_| (rnd() * 10.0).round()).collect()).collect();
                let a = assign(&cost);
                let mut seen: Vec<usize> = a.iter().flatten().copied().collect();
                assert_eq!(seen.len(), rows.min(cols), "{cost:?} -> {a:?}");
                seen.sort_unstable();
                seen.dedup();
                assert_eq!(seen.len(), rows.min(cols), "a column used twice: {a:?}");
                assert!((total(&cost, &a) - best(&cost)).abs() < 1e-9, "{cost:?}: {a:?} costs {}, the best is {}", total(&cost, &a), best(&cost));
            }
        }
        assert!(assign(&[]).is_empty());
    }
}
