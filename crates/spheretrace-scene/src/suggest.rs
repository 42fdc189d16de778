//! "Did you mean …?": the closest known name by edit distance.

/// Edit distance between `a` and `b` in characters: insertions,
/// deletions, substitutions and transpositions of neighbours (`fvo` →
/// `fov` is one edit), the "optimal string alignment" distance.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let w = b.len() + 1;
    let mut d = vec![0usize; (a.len() + 1) * w];
    for i in 0..=a.len() {
        d[i * w] = i;
    }
    for (j, cell) in d.iter_mut().enumerate().take(w) {
        *cell = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut v = (d[(i - 1) * w + j] + 1).min(d[i * w + j - 1] + 1).min(d[(i - 1) * w + j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                v = v.min(d[(i - 2) * w + j - 2] + 1);
            }
            d[i * w + j] = v;
        }
    }
    d[a.len() * w + b.len()]
}

/// The candidate closest to `name`, if it is close enough to be a likely
/// typo: at most a third of the name's length in edits (at least one) and
/// fewer edits than either name has characters (so `y` does not suggest
/// `E`), or the same name in another case. Ties go to the first candidate.
pub fn closest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let limit = (name.chars().count() / 3).max(1);
    let lower = name.to_lowercase();
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        if c == name {
            continue;
        }
        let d = if c.to_lowercase() == lower { 0 } else { edit_distance(&lower, &c.to_lowercase()) };
        let shortest = name.chars().count().min(c.chars().count());
        if d <= limit && d < shortest && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances() {
        assert_eq!(edit_distance("spher", "sphere"), 1);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("fvo", "fov"), 1);
    }

    #[test]
    fn closest_names() {
        let names = ["sphere", "box", "smooth_union", "rotate_x", "rotate_y"];
        assert_eq!(closest("spher", names), Some("sphere"));
        assert_eq!(closest("smoothunion", names), Some("smooth_union"));
        assert_eq!(closest("rotatex", names), Some("rotate_x"));
        assert_eq!(closest("Box", names), Some("box"));
        assert_eq!(closest("teapot", names), None);
        assert_eq!(closest("y", ["E", "PI"]), None);
    }
}
