//! Turning raw data into drawable geometry: skip undrawable points, break lines there, and
//! clip to the axis ranges (in axis space, where the renderer draws straight segments), so
//! nothing is drawn outside the plotting area and pixel coordinates never overflow.

use super::axis::Axis;

type P = (f64, f64);

/// The drawable geometry of a point sequence, in data units.
#[derive(Debug, Default, PartialEq)]
pub(crate) struct Geometry {
    /// Polylines of at least two points.
    pub lines: Vec<Vec<P>>,
    /// Points that lie inside the ranges but have no drawable neighbour (lines only).
    pub isolated: Vec<P>,
}

/// The two axes, for mapping between data and axis space.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Frame {
    pub x: Axis,
    pub y: Axis,
}

impl Frame {
    fn to_axis(&self, (x, y): P) -> Option<P> {
        Some((Axis::to_axis(self.x.log, x)?, Axis::to_axis(self.y.log, y)?))
    }

    fn to_data(&self, (tx, ty): P) -> P {
        (self.x.from_axis(tx), self.y.from_axis(ty))
    }

    fn contains(&self, (tx, ty): P) -> bool {
        self.x.contains(tx) && self.y.contains(ty)
    }

    /// The drawable points inside the ranges (for markers).
    pub(crate) fn points(&self, pts: impl Iterator<Item = P>) -> Vec<P> {
        pts.filter(|&p| self.to_axis(p).is_some_and(|t| self.contains(t)))
            .collect()
    }

    /// Polylines through consecutive drawable points, clipped to the ranges. With `closed`,
    /// the last point connects back to the first.
    pub(crate) fn polyline(&self, pts: impl Iterator<Item = P>, closed: bool) -> Geometry {
        let mapped: Vec<Option<P>> = pts.map(|p| self.to_axis(p)).collect();
        let mut segments: Vec<(usize, usize)> = (1..mapped.len()).map(|i| (i - 1, i)).collect();
        if closed && mapped.len() > 2 {
            segments.push((mapped.len() - 1, 0));
        }
        let mut geo = Geometry::default();
        let mut current: Vec<P> = Vec::new();
        let mut touched = vec![false; mapped.len()];
        for (i, j) in segments {
            let (Some(a), Some(b)) = (mapped[i], mapped[j]) else {
                flush(&mut current, &mut geo.lines);
                continue;
            };
            touched[i] = true;
            touched[j] = true;
            let Some((ca, cb)) = clip_segment(a, b, self) else {
                flush(&mut current, &mut geo.lines);
                continue;
            };
            let (da, db) = (self.to_data(ca), self.to_data(cb));
            if current.last() != Some(&da) {
                flush(&mut current, &mut geo.lines);
                current.push(da);
            }
            current.push(db);
        }
        flush(&mut current, &mut geo.lines);
        for (k, t) in mapped.iter().enumerate() {
            if let Some(t) = t {
                if !touched[k] && self.contains(*t) {
                    geo.isolated.push(self.to_data(*t));
                }
            }
        }
        geo
    }
}

fn flush(current: &mut Vec<P>, lines: &mut Vec<Vec<P>>) {
    if current.len() >= 2 {
        lines.push(std::mem::take(current));
    } else {
        current.clear();
    }
}

/// Liang–Barsky clipping of segment `a`–`b` (axis space) to the frame's rectangle.
fn clip_segment(a: P, b: P, f: &Frame) -> Option<(P, P)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut u0, mut u1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - f.x.t0),
        (dx, f.x.t1 - a.0),
        (-dy, a.1 - f.y.t0),
        (dy, f.y.t1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                u0 = u0.max(r);
            } else {
                u1 = u1.min(r);
            }
        }
    }
    if !(u0 <= u1) {
        return None;
    }
    let at = |u: f64| {
        if u == 0.0 {
            a
        } else if u == 1.0 {
            b
        } else {
            (a.0 + u * dx, a.1 + u * dy)
        }
    };
    Some((at(u0), at(u1)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit() -> Frame {
        let ax = Axis {
            log: false,
            t0: 0.0,
            t1: 1.0,
        };
        Frame { x: ax, y: ax }
    }

    #[test]
    fn breaks_on_nan_and_clips() {
        let f = unit();
        let pts = [
            (0.1, 0.1),
            (0.2, 0.2),
            (f64::NAN, 0.5),
            (0.5, 0.5),
            (2.0, 0.5),
        ];
        let g = f.polyline(pts.into_iter(), false);
        assert_eq!(
            g.lines,
            vec![vec![(0.1, 0.1), (0.2, 0.2)], vec![(0.5, 0.5), (1.0, 0.5)]]
        );
        assert!(g.isolated.is_empty());
        let g = f.polyline([(0.5, 0.5)].into_iter(), false);
        assert_eq!(g.isolated, vec![(0.5, 0.5)]);
        let g = f.polyline([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)].into_iter(), true);
        assert_eq!(g.lines.len(), 1);
        assert_eq!(g.lines[0].len(), 4);
    }
}
