//! From a study file to its points: each `[[vary]]` entry's values (a list, a spaced range or a
//! Latin-hypercube sample), zipped within a group, groups crossed, for every base they apply to.
//! The order is fixed by the file: bases in order, then the first group slowest.

use serde::{Deserialize, Serialize};

use super::spec::{Spacing, Spec};
use super::StudyError;

/// One point of a study: a base scenario with one value for every entry that applies to it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// Index over the whole study, from 0.
    pub index: usize,
    /// Index of its base.
    pub base: usize,
    /// (vary entry, value) for every entry that applies to the base, in file order.
    pub values: Vec<(usize, toml::Value)>,
    /// Every `--set` argument of the run: the study's, the base's, then the values.
    pub overrides: Vec<String>,
}

/// The generator of the Latin-hypercube sample: SplitMix64 (Steele, Lea and Flood 2014), written
/// out so that a seed gives the same sample with any version of any crate.
#[derive(Debug, Clone)]
pub(crate) struct SplitMix64(pub(crate) u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform on [0, 1), 53 bits.
    pub(crate) fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A standard normal number (Box–Muller, one of each pair).
    pub(crate) fn normal(&mut self) -> f64 {
        let u = 1.0 - self.uniform();
        let v = self.uniform();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }

    /// Uniform on 0..n.
    fn below(&mut self, n: usize) -> usize {
        (self.uniform() * n as f64) as usize
    }
}

/// The value at fraction `f` ∈ [0, 1] of `[low, high]`.
pub(super) fn at(range: [f64; 2], spacing: Spacing, f: f64) -> f64 {
    let [low, high] = range;
    if f >= 1.0 {
        return high;
    }
    match spacing {
        Spacing::Linear => low + (high - low) * f,
        Spacing::Log => low * (high / low).powf(f),
    }
}

/// The Latin-hypercube rows of the sampled entries `dims`: `count` rows, one stratum of each
/// dimension per row, the strata of each dimension a seeded permutation.
fn latin_hypercube(spec: &Spec, dims: &[usize], count: usize, seed: u64) -> Vec<Vec<toml::Value>> {
    let mut rng = SplitMix64(seed);
    let columns: Vec<Vec<f64>> = dims
        .iter()
        .map(|&v| {
            let mut strata: Vec<usize> = (0..count).collect();
            for i in (1..count).rev() {
                strata.swap(i, rng.below(i + 1));
            }
            let entry = &spec.vary[v];
            let range = entry.range.expect("sampled entries have a range");
            strata.iter().map(|&s| at(range, entry.spacing, (s as f64 + rng.uniform()) / count as f64)).collect()
        })
        .collect();
    (0..count).map(|i| columns.iter().map(|c| toml::Value::Float(c[i])).collect()).collect()
}

/// The values of a gridded entry.
fn grid_values(spec: &Spec, v: usize) -> Vec<toml::Value> {
    let entry = &spec.vary[v];
    match (&entry.values, entry.range, entry.count) {
        (Some(values), _, _) => values.clone(),
        (None, Some(range), Some(n)) => (0..n)
            .map(|i| toml::Value::Float(at(range, entry.spacing, if n == 1 { 0.0 } else { i as f64 / (n - 1) as f64 })))
            .collect(),
        _ => Vec::new(),
    }
}

/// A group of zipped entries and its rows (one value per entry).
struct Group {
    entries: Vec<usize>,
    rows: Vec<Vec<toml::Value>>,
}

/// Checks the structure of the file (each rule names its key) and forms the groups.
fn groups(spec: &Spec) -> Result<Vec<Group>, StudyError> {
    check_entries(spec)?;
    // Groups in order of first appearance; the sampled entries are one group at the first's place.
    let mut names: Vec<Option<String>> = Vec::new();
    let mut members: Vec<Vec<usize>> = Vec::new();
    for (i, v) in spec.vary.iter().enumerate() {
        let name =
            if spec.sampled(i) { Some("\0sample".to_string()) } else { v.group.clone().or(Some(format!("\0{i}"))) };
        match names.iter().position(|n| *n == name) {
            Some(g) => members[g].push(i),
            None => {
                names.push(name);
                members.push(vec![i]);
            }
        }
    }
    members.into_iter().map(|entries| group(spec, entries)).collect()
}

/// The most points a study may have: a million 8 s runs are ten days on 2 cores, and every
/// point is described and checked before the first run, so a larger study is refused before
/// it fills the memory.
pub const MAX_POINTS: usize = 1_000_000;

/// The bases, the sample and each `[[vary]]` entry on its own: labels, values or a range with a
/// count, the bases they name.
fn check_entries(spec: &Spec) -> Result<(), StudyError> {
    if spec.bases.is_empty() {
        return Err(StudyError::invalid("base".into(), "[]", "a study needs at least one [[base]]"));
    }
    for (i, b) in spec.bases.iter().enumerate() {
        if b.label.is_empty() || spec.bases[..i].iter().any(|o| o.label == b.label) {
            return Err(StudyError::invalid(
                format!("base[{i}].label"),
                format!("{:?}", b.label),
                "labels must be non-empty and unique",
            ));
        }
    }
    if let Some(s) = &spec.sample {
        if s.count == 0 {
            return Err(StudyError::invalid("sample.count".into(), 0, "must be ≥ 1"));
        }
        if s.count > MAX_POINTS {
            return Err(StudyError::invalid("sample.count".into(), s.count, &format!("must be ≤ {MAX_POINTS}")));
        }
        if spec.optimise.is_some() {
            return Err(StudyError::invalid("sample".into(), "[sample]", "a study samples or optimises, not both"));
        }
    }
    for (i, v) in spec.vary.iter().enumerate() {
        let key = |field: &str| format!("vary[{i}].{field}");
        if v.key.is_empty() || v.key.contains('=') {
            return Err(StudyError::invalid(
                key("key"),
                format!("{:?}", v.key),
                "must be a dotted scenario key, e.g. `unbalance.force`",
            ));
        }
        if spec.vary[..i].iter().any(|o| o.key == v.key) {
            return Err(StudyError::invalid(
                key("key"),
                format!("{:?}", v.key),
                "each key is varied by one entry only",
            ));
        }
        match (&v.values, v.range, v.count) {
            (Some(_), Some(_), _) | (None, None, _) => {
                return Err(StudyError::invalid(key("values"), &v.key, "give either `values` or `range`"));
            }
            (Some(values), None, count) => {
                if values.is_empty() {
                    return Err(StudyError::invalid(key("values"), "[]", "give at least one value"));
                }
                if count.is_some() {
                    return Err(StudyError::invalid(key("count"), count.unwrap_or(0), "`count` belongs to a `range`"));
                }
            }
            (None, Some([low, high]), count) => {
                if !(low.is_finite() && high.is_finite() && low < high) {
                    return Err(StudyError::invalid(
                        key("range"),
                        format!("[{low}, {high}]"),
                        "must be finite numbers, low < high",
                    ));
                }
                if v.spacing == Spacing::Log && low <= 0.0 {
                    return Err(StudyError::invalid(
                        key("range"),
                        format!("[{low}, {high}]"),
                        "a log range must lie above 0",
                    ));
                }
                match count {
                    Some(0) => return Err(StudyError::invalid(key("count"), 0, "must be ≥ 1")),
                    Some(n) if n > MAX_POINTS => {
                        return Err(StudyError::invalid(key("count"), n, &format!("must be ≤ {MAX_POINTS}")))
                    }
                    None if spec.sample.is_none() && spec.optimise.is_none() => {
                        return Err(StudyError::invalid(
                            key("count"),
                            "(none)",
                            "a range needs a `count`, or a [sample] or an [optimise] to draw it",
                        ));
                    }
                    None if v.group.is_some() => {
                        return Err(StudyError::invalid(
                            key("group"),
                            format!("{:?}", v.group),
                            "sampled entries form one group of their own",
                        ));
                    }
                    _ => {}
                }
            }
        }
        if let Some(labels) = &v.bases {
            if let Some(bad) = labels.iter().find(|l| spec.base_index(l).is_none()) {
                return Err(StudyError::invalid(key("bases"), format!("{bad:?}"), "names no [[base]] label"));
            }
        }
        if let Some(start) = v.start {
            let inside = v.range.is_some_and(|[low, high]| (low..=high).contains(&start));
            if !(spec.optimise.is_some() && spec.sampled(i) && inside) {
                return Err(StudyError::invalid(
                    key("start"),
                    start,
                    "belongs to an optimised `range` (no `count`, an [optimise]), inside it",
                ));
            }
        }
    }
    check_optimise(spec)
}

/// Checks `[optimise]` and its entries (each rule names its key).
fn check_optimise(spec: &Spec) -> Result<(), StudyError> {
    let Some(o) = &spec.optimise else { return Ok(()) };
    if o.generations == 0 {
        return Err(StudyError::invalid("optimise.generations".into(), 0, "must be ≥ 1"));
    }
    if let Some(p) = o.population.filter(|&p| p < 2) {
        return Err(StudyError::invalid("optimise.population".into(), p, "must be ≥ 2"));
    }
    let designs = o.generations.checked_mul(o.population.unwrap_or(2));
    if designs.is_none_or(|d| d > MAX_POINTS) {
        return Err(StudyError::invalid(
            "optimise.generations".into(),
            o.generations,
            &format!("generations × population must be ≤ {}", MAX_POINTS),
        ));
    }
    if !(o.sigma.is_finite() && o.sigma > 0.0) {
        return Err(StudyError::invalid("optimise.sigma".into(), o.sigma, "must be > 0"));
    }
    let entries = spec.optimised();
    let Some(&first) = entries.first() else {
        return Err(StudyError::invalid(
            "optimise".into(),
            "[optimise]",
            "needs at least one [[vary]] `range` without a `count` to search",
        ));
    };
    for &v in &entries {
        if spec.vary[v].condition {
            return Err(StudyError::invalid(
                format!("vary[{v}].condition"),
                true,
                "an optimised entry is a design parameter",
            ));
        }
    }
    let bases: Vec<usize> = (0..spec.bases.len()).filter(|&b| spec.applies(first, b)).collect();
    if bases.len() != 1 {
        return Err(StudyError::invalid(
            format!("vary[{first}].bases"),
            bases.len(),
            "the optimised entries apply to exactly one base",
        ));
    }
    Ok(())
}

/// One group of zipped entries and its rows: the Latin-hypercube sample, or the entries' values
/// zipped (equal counts).
fn group(spec: &Spec, entries: Vec<usize>) -> Result<Group, StudyError> {
    let first = &spec.vary[entries[0]];
    for &e in &entries[1..] {
        let v = &spec.vary[e];
        if v.condition != first.condition || v.bases != first.bases {
            return Err(StudyError::invalid(
                format!("vary[{e}].group"),
                format!("{:?}", v.group.as_deref().unwrap_or("sample")),
                "entries zipped together must agree on `condition` and `bases`",
            ));
        }
    }
    let rows = if spec.sampled(entries[0]) && spec.optimise.is_some() {
        spec.drawn.iter().map(|row| row.iter().map(|&x| toml::Value::Float(x)).collect()).collect()
    } else if spec.sampled(entries[0]) {
        let s = spec.sample.expect("sampled entries imply [sample] or [optimise]");
        latin_hypercube(spec, &entries, s.count, s.seed)
    } else {
        let columns: Vec<Vec<toml::Value>> = entries.iter().map(|&e| grid_values(spec, e)).collect();
        let n = columns[0].len();
        if let Some((e, c)) = entries.iter().zip(&columns).find(|(_, c)| c.len() != n) {
            return Err(StudyError::invalid(
                format!("vary[{e}]"),
                c.len(),
                &format!("zipped entries need equal counts ({} has {n})", spec.vary[entries[0]].key),
            ));
        }
        (0..n).map(|i| columns.iter().map(|c| c[i].clone()).collect()).collect()
    };
    Ok(Group { entries, rows })
}

/// A value as the right-hand side of `--set KEY=VALUE` (floats keep a decimal point and every bit).
pub fn literal(value: &toml::Value) -> String {
    match value {
        toml::Value::Float(f) => format!("{f:?}"),
        other => other.to_string(),
    }
}

/// Every point of the study, in the study's order. An optimisation's points come after every
/// other base's, row by row, so that the points of a new generation append to the study.
pub fn expand(spec: &Spec) -> Result<Vec<Point>, StudyError> {
    let groups = groups(spec)?;
    let sample_group = groups.iter().position(|g| spec.sampled(g.entries[0]));
    let mut points = Vec::new();
    let mut rows_of: Vec<Option<usize>> = Vec::new();
    for b in 0..spec.bases.len() {
        let own: Vec<&Group> = groups.iter().filter(|g| spec.applies(g.entries[0], b)).collect();
        let total = own
            .iter()
            .try_fold(1usize, |n, g| n.checked_mul(g.rows.len()))
            .filter(|&n| n <= MAX_POINTS - points.len())
            .ok_or_else(|| {
                let sizes: Vec<String> = own.iter().map(|g| g.rows.len().to_string()).collect();
                StudyError::invalid(
                    format!("base[{b}]"),
                    format!("{:?} × {}", spec.bases[b].label, sizes.join(" × ")),
                    &format!("a study has at most {MAX_POINTS} points"),
                )
            })?;
        for n in 0..total {
            // Mixed radix, the last group fastest.
            let mut rest = n;
            let mut picks = vec![0; own.len()];
            for (g, group) in own.iter().enumerate().rev() {
                picks[g] = rest % group.rows.len();
                rest /= group.rows.len();
            }
            let mut values: Vec<(usize, toml::Value)> = own
                .iter()
                .zip(&picks)
                .flat_map(|(g, &r)| g.entries.iter().copied().zip(g.rows[r].iter().cloned()))
                .collect();
            values.sort_by_key(|(v, _)| *v);
            let mut overrides = spec.study.set.clone();
            overrides.extend(spec.bases[b].set.iter().cloned());
            overrides.extend(values.iter().map(|(v, x)| format!("{}={}", spec.vary[*v].key, literal(x))));
            rows_of.push(
                sample_group.and_then(|s| own.iter().position(|g| std::ptr::eq(*g, &groups[s])).map(|g| picks[g])),
            );
            points.push(Point { index: points.len(), base: b, values, overrides });
        }
    }
    if spec.optimise.is_some() {
        let mut order: Vec<usize> = (0..points.len()).collect();
        order.sort_by_key(|&p| rows_of[p].map_or(0, |r| r + 1));
        points = order.iter().enumerate().map(|(i, &p)| Point { index: i, ..points[p].clone() }).collect();
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> Spec {
        toml::from_str(text).unwrap()
    }

    const BASES: &str =
        "[study]\nname='t'\n[[base]]\nlabel='a'\nscenario='a.toml'\n[[base]]\nlabel='b'\nscenario='b.toml'\n";

    #[test]
    fn groups_cross_and_zip_with_the_first_slowest() {
        let s = spec(&format!(
            "{BASES}[[vary]]\nkey='x'\nvalues=[1,2]\n[[vary]]\nkey='y'\nrange=[1.0,100.0]\ncount=3\nspacing='log'\ngroup='g'\n\
             [[vary]]\nkey='z'\nvalues=['p','q','r']\ngroup='g'\nbases=['b']\n"
        ));
        assert!(matches!(expand(&s), Err(StudyError::Invalid { .. })), "a zipped group must agree on bases");
        let s = spec(&format!(
            "{BASES}[[vary]]\nkey='x'\nvalues=[1,2]\n[[vary]]\nkey='y'\nrange=[1.0,100.0]\ncount=3\nspacing='log'\ngroup='g'\nbases=['b']\n\
             [[vary]]\nkey='z'\nvalues=['p','q','r']\ngroup='g'\nbases=['b']\n"
        ));
        let p = expand(&s).unwrap();
        assert_eq!(p.len(), 2 + 6);
        assert_eq!(p[0].overrides, ["x=1"]);
        assert_eq!(p[2].overrides, ["x=1", "y=1.0", "z=\"p\""]);
        assert_eq!(p[3].overrides, ["x=1", "y=10.0", "z=\"q\""]);
        assert_eq!(p[4].overrides, ["x=1", "y=100.0", "z=\"r\""]);
        assert_eq!(p[5].overrides, ["x=2", "y=1.0", "z=\"p\""]);
        assert!(p.iter().enumerate().all(|(i, q)| q.index == i));
    }

    /// Every stratum of every dimension holds exactly one sample, the same seed gives the same
    /// bits, another seed another sample.
    #[test]
    fn the_latin_hypercube_fills_each_stratum_once() {
        let text = |seed: u64| {
            format!(
                "{BASES}[sample]\nmethod='latin-hypercube'\ncount=16\nseed={seed}\n[[vary]]\nkey='u'\nrange=[0.0,1.0]\n\
                 [[vary]]\nkey='w'\nrange=[10.0,1000.0]\nspacing='log'\n[[vary]]\nkey='c'\nvalues=[1,2]\ncondition=true\n"
            )
        };
        let p = expand(&spec(&text(7))).unwrap();
        assert_eq!(p.len(), 2 * 16 * 2);
        let column = |v: usize| -> Vec<f64> {
            p.iter().filter(|q| q.base == 0).step_by(2).map(|q| q.values[v].1.as_float().unwrap()).collect()
        };
        let mut u: Vec<usize> = column(0).iter().map(|x| (x * 16.0) as usize).collect();
        let mut w: Vec<usize> = column(1).iter().map(|x| ((x / 10.0).log10() / 2.0 * 16.0) as usize).collect();
        u.sort();
        w.sort();
        assert_eq!(u, (0..16).collect::<Vec<_>>());
        assert_eq!(w, (0..16).collect::<Vec<_>>());
        let again = expand(&spec(&text(7))).unwrap();
        assert!(p.iter().zip(&again).all(|(a, b)| a.overrides == b.overrides));
        assert_ne!(expand(&spec(&text(8))).unwrap()[0].overrides, p[0].overrides);
    }

    #[test]
    fn bad_entries_name_their_key() {
        let cases = [
            ("[[vary]]\nkey='x'\n", "vary[0].values"),
            ("[[vary]]\nkey='x'\nrange=[2.0,1.0]\ncount=2\n", "vary[0].range"),
            ("[[vary]]\nkey='x'\nrange=[0.0,1.0]\ncount=2\nspacing='log'\n", "vary[0].range"),
            ("[[vary]]\nkey='x'\nrange=[0.0,1.0]\n", "vary[0].count"),
            ("[[vary]]\nkey='x'\nvalues=[1]\nbases=['c']\n", "vary[0].bases"),
            ("[[vary]]\nkey='x'\nvalues=[1]\n[[vary]]\nkey='x'\nvalues=[2]\n", "vary[1].key"),
            ("[[vary]]\nkey='x'\nvalues=[1,2]\ngroup='g'\n[[vary]]\nkey='y'\nvalues=[2]\ngroup='g'\n", "vary[1]"),
        ];
        for (text, key) in cases {
            match expand(&spec(&format!("{BASES}{text}"))) {
                Err(StudyError::Invalid { key: k, .. }) => assert_eq!(k, key, "{text}"),
                other => panic!("{text}: {other:?}"),
            }
        }
    }
}
