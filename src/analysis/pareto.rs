//! Pareto analysis (DESIGN §7): non-dominated sorting into ranked fronts, crowding distance,
//! hypervolume and the knee. Every objective is minimised here (a maximised column enters
//! negated).
//!
//! Two objectives sort in O(N log N) (Jensen 2003: points in lexicographic order, each placed on
//! the first front whose last member does not dominate it, found by binary search); more
//! objectives use Deb's fast non-dominated sort, O(k N²).

/// Whether a dominates b: no worse in every objective and better in one.
pub fn dominates(a: &[f64], b: &[f64]) -> bool {
    let mut better = false;
    for (x, y) in a.iter().zip(b) {
        if x > y {
            return false;
        }
        better |= x < y;
    }
    better
}

/// Rank of every point (1 = non-dominated); `points[i]` holds point i's objectives. Points
/// with a non-finite objective get rank 0 (not ranked).
pub fn ranks<P: AsRef<[f64]>>(points: &[P]) -> Vec<u32> {
    let finite: Vec<usize> = (0..points.len())
        .filter(|&i| points[i].as_ref().iter().all(|v| v.is_finite()))
        .collect();
    let mut rank = vec![0u32; points.len()];
    if finite.is_empty() {
        return rank;
    }
    if points[finite[0]].as_ref().len() == 2 {
        ranks_2d(points, &finite, &mut rank);
    } else {
        ranks_deb(points, &finite, &mut rank);
    }
    rank
}

fn ranks_2d<P: AsRef<[f64]>>(points: &[P], finite: &[usize], rank: &mut [u32]) {
    // Lexicographic order of (f1, f2), sorted as contiguous tuples.
    let mut order: Vec<(f64, f64, usize)> = finite
        .iter()
        .map(|&i| (points[i].as_ref()[0], points[i].as_ref()[1], i))
        .collect();
    order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    // The last member of each front so far; along the order a front's f2 only falls.
    let mut last: Vec<(f64, f64)> = Vec::new();
    for &(f1, f2, p) in &order {
        // Fronts dominating p come first (their last members' f2 rise with the front).
        let k = last.partition_point(|&(q1, q2)| dominates(&[q1, q2], &[f1, f2]));
        if k == last.len() {
            last.push((f1, f2));
        } else {
            last[k] = (f1, f2);
        }
        rank[p] = k as u32 + 1;
    }
}

fn ranks_deb<P: AsRef<[f64]>>(points: &[P], finite: &[usize], rank: &mut [u32]) {
    let r = fronts_by(finite.len(), |i, j| {
        dominates(points[finite[i]].as_ref(), points[finite[j]].as_ref())
    });
    for (&i, r) in finite.iter().zip(r) {
        rank[i] = r;
    }
}

/// Deb's fast non-dominated sort (Deb et al. 2002, §III-A, O(N²) comparisons) of `n` members
/// under `dominates(i, j)`: each member's front, 1 for the members nothing dominates.
pub fn fronts_by(n: usize, dominates: impl Fn(usize, usize) -> bool) -> Vec<u32> {
    let mut dominated: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut count = vec![0usize; n];
    for i in 0..n {
        for j in i + 1..n {
            if dominates(i, j) {
                dominated[i].push(j);
                count[j] += 1;
            } else if dominates(j, i) {
                dominated[j].push(i);
                count[i] += 1;
            }
        }
    }
    let mut rank = vec![0u32; n];
    let mut front: Vec<usize> = (0..n).filter(|&i| count[i] == 0).collect();
    let mut r = 1;
    while !front.is_empty() {
        let mut next = Vec::new();
        for &i in &front {
            rank[i] = r;
            for &j in &dominated[i] {
                count[j] -= 1;
                if count[j] == 0 {
                    next.push(j);
                }
            }
        }
        front = next;
        r += 1;
    }
    rank
}

/// Crowding distance of each member of one front (Deb et al. 2002): the sum over objectives of
/// the normalised gap between its neighbours; the extremes of each objective get infinity.
pub fn crowding_distance(front: &[&[f64]]) -> Vec<f64> {
    let n = front.len();
    let mut d = vec![0.0; n];
    if n == 0 {
        return d;
    }
    let columns: Vec<Vec<f64>> = (0..front[0].len())
        .map(|m| front.iter().map(|p| p[m]).collect())
        .collect();
    for col in &columns {
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| col[a].total_cmp(&col[b]));
        let (lo, hi) = (col[order[0]], col[order[n - 1]]);
        d[order[0]] = f64::INFINITY;
        d[order[n - 1]] = f64::INFINITY;
        if hi > lo {
            for w in order.windows(3) {
                d[w[1]] += (col[w[2]] - col[w[0]]) / (hi - lo);
            }
        }
    }
    d
}

/// Hypervolume dominated by `front` and bounded by `reference` (which every counted point must
/// dominate), for 2 or 3 objectives: exact, by sweeping the first objective (2-D) or slicing
/// the third (3-D). None for other dimensions.
pub fn hypervolume(front: &[&[f64]], reference: &[f64]) -> Option<f64> {
    let inside: Vec<&[f64]> = front
        .iter()
        .copied()
        .filter(|p| p.iter().zip(reference).all(|(x, r)| x < r))
        .collect();
    match reference.len() {
        2 => Some(hypervolume_2d(&inside, reference)),
        3 => {
            let mut order = inside.clone();
            order.sort_by(|a, b| a[2].total_cmp(&b[2]));
            let mut volume = 0.0;
            for (i, p) in order.iter().enumerate() {
                let top = order.get(i + 1).map_or(reference[2], |q| q[2]);
                if top > p[2] {
                    let slice: Vec<&[f64]> = order[..=i].to_vec();
                    volume += hypervolume_2d(&slice, reference) * (top - p[2]);
                }
            }
            Some(volume)
        }
        _ => None,
    }
}

fn hypervolume_2d(points: &[&[f64]], reference: &[f64]) -> f64 {
    let mut order: Vec<&[f64]> = points.to_vec();
    order.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let mut area = 0.0;
    let mut ceiling = reference[1];
    for p in order {
        if p[1] < ceiling {
            area += (reference[0] - p[0]) * (ceiling - p[1]);
            ceiling = p[1];
        }
    }
    area
}

/// The knee of a front: in objectives normalised to [0, 1] over the front, the member farthest
/// on the ideal side of the hyperplane through the extreme members (for two objectives the
/// line through the ends). None for fronts of fewer than three members or a degenerate plane.
pub fn knee(front: &[&[f64]]) -> Option<usize> {
    let n = front.len();
    let k = front.first()?.len();
    if n < 3 {
        return None;
    }
    let lo: Vec<f64> = (0..k)
        .map(|m| front.iter().map(|p| p[m]).fold(f64::INFINITY, f64::min))
        .collect();
    let hi: Vec<f64> = (0..k)
        .map(|m| front.iter().map(|p| p[m]).fold(f64::NEG_INFINITY, f64::max))
        .collect();
    let norm = |p: &[f64]| -> Vec<f64> {
        (0..k)
            .map(|m| {
                if hi[m] > lo[m] {
                    (p[m] - lo[m]) / (hi[m] - lo[m])
                } else {
                    0.0
                }
            })
            .collect()
    };
    // Extreme members: the worst in each objective (for two objectives, the front's ends),
    // ties going to the member best in the others.
    let rest = |p: &[f64], m: usize| p.iter().sum::<f64>() - p[m];
    let extremes: Vec<Vec<f64>> = (0..k)
        .map(|m| {
            let i = (0..n)
                .max_by(|&a, &b| {
                    front[a][m]
                        .total_cmp(&front[b][m])
                        .then(rest(front[b], m).total_cmp(&rest(front[a], m)))
                })
                .unwrap_or(0);
            norm(front[i])
        })
        .collect();
    // Plane w·x = 1 through the extremes: solve E w = 1 by Gaussian elimination.
    let mut a: Vec<Vec<f64>> = extremes
        .iter()
        .map(|e| {
            let mut row = e.clone();
            row.push(1.0);
            row
        })
        .collect();
    for c in 0..k {
        let pivot = (c..k).max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))?;
        if a[pivot][c].abs() < 1e-12 {
            return None;
        }
        a.swap(c, pivot);
        let pivot_row = a[c].clone();
        for (r, row) in a.iter_mut().enumerate() {
            if r != c {
                let f = row[c] / pivot_row[c];
                for (x, p) in row[c..].iter_mut().zip(&pivot_row[c..]) {
                    *x -= f * p;
                }
            }
        }
    }
    let w: Vec<f64> = (0..k).map(|c| a[c][k] / a[c][c]).collect();
    let norm_w = w.iter().map(|x| x * x).sum::<f64>().sqrt();
    // Signed distance below the plane (towards the ideal point at the origin).
    (0..n)
        .map(|i| {
            let x = norm(front[i]);
            let d = (1.0 - w.iter().zip(&x).map(|(a, b)| a * b).sum::<f64>()) / norm_w;
            (i, d)
        })
        .filter(|(_, d)| *d > 0.0)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

/// An objective: a numeric column, minimised unless `maximize`.
#[derive(Clone, Debug, PartialEq)]
pub struct Objective {
    pub column: String,
    pub maximize: bool,
}

impl Objective {
    /// The objectives of `--minimize` and `--maximize` columns, in that order.
    pub fn from_args(minimize: &[String], maximize: &[String]) -> Vec<Objective> {
        let objective = |maximize: bool| {
            move |c: &String| Objective {
                column: c.clone(),
                maximize,
            }
        };
        minimize
            .iter()
            .map(objective(false))
            .chain(maximize.iter().map(objective(true)))
            .collect()
    }
}

/// One group's front (all rows when there is no `--by`).
#[derive(Clone, Debug, PartialEq)]
pub struct FrontSummary {
    /// Rows of the group, ranked rows (every objective finite), rows on the first front.
    pub rows: usize,
    pub ranked: usize,
    pub front: usize,
    /// In the objectives' own units and senses.
    pub reference: Vec<f64>,
    pub hypervolume: Option<f64>,
    /// Row index of the knee.
    pub knee_row: Option<usize>,
    /// A row of the group (for its `by` value).
    pub first_row: usize,
}

/// Per row: its rank (0: not ranked), crowding distance within its front, whether it is its
/// group's knee; and each group's summary.
pub struct Analysis {
    pub rank: Vec<u32>,
    pub crowding: Vec<Option<f64>>,
    pub knee: Vec<bool>,
    pub groups: Vec<FrontSummary>,
}

/// The objective values of `table` in minimisation form (maximised columns negated; nulls NaN).
pub fn minimisation_values(
    table: &arrow::record_batch::RecordBatch,
    objectives: &[Objective],
) -> Result<Vec<Vec<f64>>, String> {
    use super::filter::not_a_column;
    let cols: Vec<Vec<f64>> = objectives
        .iter()
        .map(|o| {
            let c = table
                .column_by_name(&o.column)
                .ok_or_else(|| not_a_column(table, &o.column, "the dataset"))?;
            let sign = if o.maximize { -1.0 } else { 1.0 };
            if !super::summary::is_number_type(c.data_type()) {
                return Err(format!("`{}` is not a numeric column", o.column));
            }
            Ok((0..table.num_rows())
                .map(|i| super::summary::number_at(c.as_ref(), i).map_or(f64::NAN, |x| sign * x))
                .collect())
        })
        .collect::<Result<_, String>>()?;
    Ok((0..table.num_rows())
        .map(|i| cols.iter().map(|c| c[i]).collect())
        .collect())
}

/// Ranks, crowding, hypervolume and knee of every group of rows. `reference` (objectives' own
/// units) bounds the hypervolume; by default each objective's worst ranked value plus a tenth
/// of its range over the group.
pub fn analyse(
    points: &[Vec<f64>],
    objectives: &[Objective],
    groups: &[Vec<usize>],
    reference: Option<&[f64]>,
) -> Analysis {
    let n = points.len();
    let k = objectives.len();
    let sign: Vec<f64> = objectives
        .iter()
        .map(|o| if o.maximize { -1.0 } else { 1.0 })
        .collect();
    let mut out = Analysis {
        rank: vec![0; n],
        crowding: vec![None; n],
        knee: vec![false; n],
        groups: Vec::new(),
    };
    for rows in groups {
        let pts: Vec<&[f64]> = rows.iter().map(|&i| points[i].as_slice()).collect();
        let r = ranks(&pts);
        for (j, &i) in rows.iter().enumerate() {
            out.rank[i] = r[j];
        }
        // Members of each front, in one pass.
        let mut by_rank: Vec<Vec<usize>> =
            vec![Vec::new(); r.iter().copied().max().unwrap_or(0) as usize + 1];
        for (j, &f) in r.iter().enumerate() {
            by_rank[f as usize].push(j);
        }
        for members in by_rank.iter().skip(1) {
            let front: Vec<&[f64]> = members.iter().map(|&j| pts[j]).collect();
            for (m, d) in members.iter().zip(crowding_distance(&front)) {
                out.crowding[rows[*m]] = Some(d);
            }
        }
        let ranked: Vec<usize> = (0..rows.len()).filter(|&j| r[j] > 0).collect();
        let reference_min: Vec<f64> = match reference {
            Some(r) => r.iter().zip(&sign).map(|(x, s)| x * s).collect(),
            None => (0..k)
                .map(|m| {
                    let (lo, hi) = ranked
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &j| {
                            (lo.min(pts[j][m]), hi.max(pts[j][m]))
                        });
                    hi + 0.1 * (hi - lo)
                })
                .collect(),
        };
        let first: &[usize] = by_rank.get(1).map_or(&[], |f| f.as_slice());
        let front: Vec<&[f64]> = first.iter().map(|&j| pts[j]).collect();
        let knee_row = knee(&front).map(|j| rows[first[j]]);
        if let Some(i) = knee_row {
            out.knee[i] = true;
        }
        out.groups.push(FrontSummary {
            rows: rows.len(),
            ranked: ranked.len(),
            front: first.len(),
            reference: reference_min
                .iter()
                .zip(&sign)
                .map(|(x, s)| x * s)
                .collect(),
            hypervolume: if ranked.is_empty() {
                None
            } else {
                hypervolume(&front, &reference_min)
            },
            knee_row,
            first_row: rows.first().copied().unwrap_or(0),
        });
    }
    out
}
