//! Evaluating the other table at the reference points: linear in `Z` within a time, linear in `t`
//! between the two bracketing times, never extrapolated.

use super::{CompareError, KeyedTable, KEY_MATCH_REL, TIME_COLUMN, Z_COLUMN};

/// The other table's `column` evaluated at the points (t, Z) by the same interpolation as
/// `compare_tables`; `None` where a point lies outside the other table's range.
pub fn resample(
    other: &KeyedTable,
    t: &[f64],
    z: Option<&[f64]>,
    column: &str,
) -> Result<Vec<Option<f64>>, CompareError> {
    let values = other.quantity(column)?;
    let index = OtherIndex::new(other);
    Ok(t.iter()
        .enumerate()
        .map(|(row, &t)| index.stencil(t, z.map(|zs| zs[row])).map(|stencil| stencil.apply(values)))
        .collect())
}

/// Rows of the other table at one output time, sorted by `Z`.
#[derive(Debug)]
struct TimeSlice {
    t: f64,
    z: Vec<f64>,
    rows: Vec<usize>,
}

/// The other table arranged for interpolation.
#[derive(Debug)]
pub(super) struct OtherIndex {
    slices: Vec<TimeSlice>,
    has_z: bool,
    t_span: f64,
    /// The smallest and largest `Z` over every time (0, 0 without `Z`).
    z_range: (f64, f64),
}

impl OtherIndex {
    /// Sort rows by `(t, Z)`; repeated `(t, Z)` rows keep the one written last
    /// ([`super::compare_tables`] refuses them before; [`resample`] reads result tables).
    pub(super) fn new(table: &KeyedTable) -> OtherIndex {
        let t = table.key(TIME_COLUMN).unwrap_or(&[]);
        let z = table.key(Z_COLUMN);
        let z_of = |row: usize| z.map_or(0.0, |z| z[row]);
        let mut order: Vec<usize> = (0..t.len()).collect();
        // Stable: equal keys stay in file order, so the last is the latest.
        order.sort_by(|&a, &b| t[a].total_cmp(&t[b]).then(z_of(a).total_cmp(&z_of(b))));
        let mut slices: Vec<TimeSlice> = Vec::new();
        for row in order {
            let slice = match slices.last_mut() {
                Some(slice) if slice.t == t[row] => slice,
                _ => {
                    slices.push(TimeSlice { t: t[row], z: Vec::new(), rows: Vec::new() });
                    let last = slices.len() - 1;
                    &mut slices[last]
                }
            };
            match (slice.z.last(), slice.rows.last_mut()) {
                (Some(&last_z), Some(last_row)) if last_z == z_of(row) => *last_row = row,
                _ => {
                    slice.z.push(z_of(row));
                    slice.rows.push(row);
                }
            }
        }
        let t_span = match (slices.first(), slices.last()) {
            (Some(first), Some(last)) => last.t - first.t,
            _ => 0.0,
        };
        let z_range = slices
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| (lo.min(s.z[0]), hi.max(s.z[s.z.len() - 1])));
        OtherIndex { slices, has_z: z.is_some(), t_span, z_range }
    }

    /// Whether `(t, Z)` lies within the other table's overall `t` range and `Z` range (over all its
    /// times): a point there without a [`OtherIndex::stencil`] falls in a gap, where the rows of
    /// the bracketing times do not reach its `Z`.
    pub(super) fn covers(&self, t: f64, z: Option<f64>) -> bool {
        let (Some(first), Some(last)) = (self.slices.first(), self.slices.last()) else {
            return false;
        };
        let within = |x: f64, lo: f64, hi: f64| {
            let slack = KEY_MATCH_REL * lo.abs().max(hi.abs()).max(hi - lo);
            x >= lo - slack && x <= hi + slack
        };
        within(t, first.t, last.t)
            && match z {
                Some(z) if self.has_z => within(z, self.z_range.0, self.z_range.1),
                _ => true,
            }
    }

    /// Rows and weights giving the other table's value at `(t, Z)`, or `None`
    /// outside its range.
    pub(super) fn stencil(&self, t: f64, z: Option<f64>) -> Option<Stencil> {
        let mut stencil = Stencil::default();
        match locate(&self.slices, |s| s.t, t, self.t_span)? {
            Bracket::At(i) => self.add_slice(&mut stencil, i, z, 1.0)?,
            Bracket::Between(i, theta) => {
                self.add_slice(&mut stencil, i, z, 1.0 - theta)?;
                self.add_slice(&mut stencil, i + 1, z, theta)?;
            }
        }
        Some(stencil)
    }

    fn add_slice(&self, stencil: &mut Stencil, i: usize, z: Option<f64>, weight: f64) -> Option<()> {
        let slice = &self.slices[i];
        let z = match z {
            Some(z) if self.has_z => z,
            _ => {
                stencil.push(slice.rows[0], weight);
                return Some(());
            }
        };
        let span = slice.z[slice.z.len() - 1] - slice.z[0];
        match locate(&slice.z, |&z| z, z, span)? {
            Bracket::At(j) => stencil.push(slice.rows[j], weight),
            Bracket::Between(j, theta) => {
                stencil.push(slice.rows[j], weight * (1.0 - theta));
                stencil.push(slice.rows[j + 1], weight * theta);
            }
        }
        Some(())
    }
}

/// Where a key falls among sorted keys.
enum Bracket {
    /// Matches entry `i` (within [`KEY_MATCH_REL`]).
    At(usize),
    /// Strictly between entries `i` and `i + 1`, at fraction `theta`.
    Between(usize, f64),
}

fn locate<T>(items: &[T], key: impl Fn(&T) -> f64, x: f64, span: f64) -> Option<Bracket> {
    let after = items.partition_point(|item| key(item) < x);
    let same = |i: usize| {
        let k = key(&items[i]);
        (k - x).abs() <= KEY_MATCH_REL * k.abs().max(x.abs()).max(span)
    };
    let nearest = [after.checked_sub(1), Some(after)]
        .into_iter()
        .flatten()
        .filter(|&i| i < items.len() && same(i))
        .min_by(|&a, &b| (key(&items[a]) - x).abs().total_cmp(&(key(&items[b]) - x).abs()));
    if let Some(i) = nearest {
        return Some(Bracket::At(i));
    }
    if after == 0 || after == items.len() {
        return None;
    }
    let (lo, hi) = (key(&items[after - 1]), key(&items[after]));
    Some(Bracket::Between(after - 1, (x - lo) / (hi - lo)))
}

/// At most four (row, weight) pairs: bilinear interpolation.
#[derive(Debug, Default)]
pub(super) struct Stencil {
    terms: [(usize, f64); 4],
    len: usize,
}

impl Stencil {
    fn push(&mut self, row: usize, weight: f64) {
        if let Some(term) = self.terms.get_mut(self.len) {
            *term = (row, weight);
            self.len += 1;
        }
    }

    pub(super) fn apply(&self, values: &[f64]) -> f64 {
        self.terms[..self.len].iter().map(|&(row, weight)| weight * values[row]).sum()
    }
}
