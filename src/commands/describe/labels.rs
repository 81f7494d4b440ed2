//! The labels of the side view of `dycurv describe`: text blocks on a white background,
//! the places a label may take, and the placement that keeps labels from overlapping (each
//! label tried at a few places in turn, the first free one taken, with a thin leader line to
//! what it names when it sits away from it).

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::output::FAMILY;

/// A rectangle in pixels, `x0 <= x1`, `y0 <= y1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Rect {
    /// Left edge.
    pub(super) x0: i32,
    /// Top edge.
    pub(super) y0: i32,
    /// Right edge.
    pub(super) x1: i32,
    /// Bottom edge.
    pub(super) y1: i32,
}

impl Rect {
    /// The rectangle of size `(w, h)` whose top left corner is `(x, y)`.
    pub(super) fn at(x: i32, y: i32, (w, h): (i32, i32)) -> Rect {
        Rect {
            x0: x,
            y0: y,
            x1: x + w,
            y1: y + h,
        }
    }
    /// Whether the two rectangles come closer than `gap` px.
    pub(super) fn overlaps(&self, o: &Rect, gap: i32) -> bool {
        self.x0 < o.x1 + gap && o.x0 < self.x1 + gap && self.y0 < o.y1 + gap && o.y0 < self.y1 + gap
    }
    /// Whether the rectangle lies within `o`.
    pub(super) fn inside(&self, o: &Rect) -> bool {
        self.x0 >= o.x0 && self.x1 <= o.x1 && self.y0 >= o.y0 && self.y1 <= o.y1
    }
    /// Whether the point `(x, y)` lies in the rectangle.
    pub(super) fn contains(&self, (x, y): (i32, i32)) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }
    /// The point of the rectangle nearest to `(x, y)`.
    pub(super) fn nearest(&self, (x, y): (i32, i32)) -> (i32, i32) {
        (x.clamp(self.x0, self.x1), y.clamp(self.y0, self.y1))
    }
}

/// The labels placed so far, and the area they must stay in.
pub(super) struct Placer {
    /// The labels (and points kept free) so far.
    pub(super) placed: Vec<Rect>,
    /// The area labels must stay in.
    pub(super) bounds: Rect,
}

impl Placer {
    /// Takes the first candidate inside the bounds that overlaps nothing placed, else the
    /// first inside the bounds, else the first.
    pub(super) fn place(&mut self, candidates: &[Rect]) -> Rect {
        let inside: Vec<&Rect> = candidates
            .iter()
            .filter(|r| r.inside(&self.bounds))
            .collect();
        let r = inside
            .iter()
            .find(|r| !self.placed.iter().any(|p| p.overlaps(r, 2)))
            .or(inside.first())
            .copied()
            .copied()
            .unwrap_or(candidates[0]);
        self.placed.push(r);
        r
    }
    /// Keeps labels off `r` (a point drawn there).
    pub(super) fn block(&mut self, r: Rect) {
        self.placed.push(r);
    }
}

/// A block of text lines on a white background: its lines, their font sizes, colour and
/// size (px).
pub(super) struct Block {
    lines: Vec<String>,
    sizes: Vec<u32>,
    colour: RGBColor,
    /// Width and height, background included (px).
    pub(super) size: (i32, i32),
}

/// Inner margin of a label's background (px).
const PAD: i32 = 3;

/// The block of `lines`, the first in a font of `first` px, the others of `rest` px.
pub(super) fn block(lines: &[String], first: u32, rest: u32, colour: RGBColor) -> Block {
    let sizes: Vec<u32> = (0..lines.len())
        .map(|i| if i == 0 { first } else { rest })
        .collect();
    let mut w = 0;
    let mut h = 0;
    for (l, s) in lines.iter().zip(&sizes) {
        let (tw, _) = (FAMILY, *s)
            .into_font()
            .box_size(l)
            .unwrap_or((l.len() as u32 * s / 2, *s));
        w = w.max(tw as i32);
        h += line_height(*s);
    }
    Block {
        lines: lines.to_vec(),
        sizes,
        colour,
        size: (w + 2 * PAD, h + 2 * PAD),
    }
}

/// A body's label block.
pub(super) fn body_block(b: &super::picture::BodyBox) -> Block {
    block(&b.lines, 14, 12, RGBColor(20, 20, 20))
}

/// The places inside a body's box `bx` where its label of `(w, h)` may go: above, below, right
/// and left of the centre of mass `c`.
pub(super) fn inside_box(c: (i32, i32), (w, h): (i32, i32), bx: &Rect) -> Vec<Rect> {
    [
        Rect::at(c.0 - w / 2, c.1 - 9 - h, (w, h)),
        Rect::at(c.0 - w / 2, c.1 + 9, (w, h)),
        Rect::at(c.0 + 9, c.1 - h / 2, (w, h)),
        Rect::at(c.0 - 9 - w, c.1 - h / 2, (w, h)),
    ]
    .into_iter()
    .filter(|r| r.inside(bx))
    .collect()
}

/// The height of a line of text of `size` px.
fn line_height(size: u32) -> i32 {
    (f64::from(size) * 1.25).round() as i32
}

/// What a drawing step returns (the backend's error as text).
pub(super) type Res = Result<(), String>;

/// Draws block `b` into `r`: its white background, then its lines.
pub(super) fn draw_block<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    b: &Block,
    r: Rect,
) -> Res {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.draw(&Rectangle::new(
        [(r.x0, r.y0), (r.x1, r.y1)],
        WHITE.mix(0.85).filled(),
    ))
    .map_err(e)?;
    let mut y = r.y0 + PAD;
    for (l, s) in b.lines.iter().zip(&b.sizes) {
        root.draw(&Text::new(
            l.clone(),
            (r.x0 + PAD, y),
            (FAMILY, *s)
                .into_font()
                .color(&b.colour)
                .pos(Pos::new(HPos::Left, VPos::Top)),
        ))
        .map_err(e)?;
        y += line_height(*s);
    }
    Ok(())
}

/// A thin grey line from `from` to the nearest point of `r`, unless `r` holds `from`.
pub(super) fn leader<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    from: (i32, i32),
    r: Rect,
) -> Res {
    if r.contains(from) {
        return Ok(());
    }
    let to = r.nearest(from);
    let d = (to.0 - from.0).abs() + (to.1 - from.1).abs();
    if d < 10 {
        return Ok(());
    }
    root.draw(&PathElement::new(
        vec![from, to],
        ShapeStyle::from(&RGBColor(130, 130, 130)).stroke_width(1),
    ))
    .map_err(|e| e.to_string())
}

/// Candidate places of a block of `size` near `(x, y)`: right, left, above, below, then on
/// rings further out.
pub(super) fn around((x, y): (i32, i32), (w, h): (i32, i32)) -> Vec<Rect> {
    let mut c = Vec::new();
    for d in [8, 24, 44, 68, 96, 130] {
        c.extend([
            Rect::at(x + d, y - h / 2, (w, h)),
            Rect::at(x - d - w, y - h / 2, (w, h)),
            Rect::at(x - w / 2, y - d - h, (w, h)),
            Rect::at(x - w / 2, y + d, (w, h)),
            Rect::at(x + d, y - d - h, (w, h)),
            Rect::at(x - d - w, y - d - h, (w, h)),
            Rect::at(x + d, y + d, (w, h)),
            Rect::at(x - d - w, y + d, (w, h)),
        ]);
    }
    c
}
