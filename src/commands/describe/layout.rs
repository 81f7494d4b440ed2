//! Drawing the side view of `dycurv describe` ([`super::picture::Picture`]) in pixels: the
//! scale (equal on both axes), the axes, the geometry, the labels placed so that they do not
//! overlap ([`super::labels`]) and the legend.

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::labels::{around, block, body_block, draw_block, inside_box, leader, Placer, Rect, Res};
use super::picture::Picture;
use crate::output::FAMILY;

/// Image width (px).
const WIDTH: u32 = 1600;
/// Left margin, holding the height axis (px).
const LEFT: i32 = 92;
/// Space left of the height axis's description (px).
const AXIS_MARGIN: i32 = 14;
/// Right margin (px).
const RIGHT: i32 = 28;
/// Band of the title and subtitle (px).
const TITLE_H: i32 = 64;
/// Band of the station axis below the plot (px).
const X_AXIS_H: i32 = 50;
/// Band of the legend below the station axis (px).
const LEGEND_H: i32 = 64;
/// Space kept above the vehicle for body labels that do not fit in their box (px).
const TOP_BAND: f64 = 124.0;
/// Space kept below the rail for the wheelset labels (px).
const BOTTOM_BAND: f64 = 92.0;
/// Largest scale (px per m): a short vehicle is not blown up.
const MAX_PX_PER_M: f64 = 150.0;

/// Element colours by kind.
fn kind_colour(kind: &str) -> RGBColor {
    match kind {
        "SpringDamper" => RGBColor(31, 119, 180),
        "Bushing" => RGBColor(23, 160, 175),
        "RotationalSpringDamper" => RGBColor(148, 103, 189),
        "CoulombFriction" => RGBColor(214, 39, 40),
        "TableSpring" => RGBColor(230, 115, 0),
        "BumpStop" => RGBColor(140, 86, 75),
        "LinearCombination" => RGBColor(44, 150, 44),
        "SpringSlider" => RGBColor(200, 80, 170),
        _ => RGBColor(90, 90, 90),
    }
}

/// Box colours by role.
fn role_colour(role: &str) -> RGBColor {
    match role {
        "Carbody" => RGBColor(70, 130, 180),
        "Frame" => RGBColor(215, 125, 40),
        "Bolster" => RGBColor(60, 150, 60),
        "AxleBox" => RGBColor(150, 90, 160),
        _ => RGBColor(120, 120, 120),
    }
}

/// The picture laid out in pixels.
pub(super) struct Scene<'a> {
    pic: &'a Picture,
    /// Pixels per display unit, both axes.
    scale: f64,
    /// Station at the left edge of the plot.
    x0: f64,
    /// Height at the top edge of the plot.
    y1: f64,
    /// Height at the bottom edge of the plot.
    y0: f64,
    /// Height of the plot (px).
    plot_h: i32,
}

impl<'a> Scene<'a> {
    /// The scale and the ranges: the vehicle's length across the plot (at most
    /// [`MAX_PX_PER_M`]), its height at the same scale with room for labels above and below.
    pub(super) fn new(pic: &'a Picture) -> Scene<'a> {
        let mut xs: Vec<f64> = Vec::new();
        let mut zs: Vec<f64> = vec![0.0];
        for b in &pic.bodies {
            xs.extend([b.centre.0 - b.half.0, b.centre.0 + b.half.0]);
            zs.extend([b.centre.1 - b.half.1, b.centre.1 + b.half.1]);
        }
        for w in &pic.wheels {
            xs.extend([w.centre.0 - w.radius, w.centre.0 + w.radius]);
            zs.extend([w.centre.1 - w.radius, w.centre.1 + w.radius]);
        }
        for l in &pic.links {
            for p in &l.points {
                xs.push(p.0);
                zs.push(p.1);
            }
        }
        let lo = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (xmin, xmax) = if xs.is_empty() {
            (-pic.per_metre, pic.per_metre)
        } else {
            (lo(&xs), hi(&xs))
        };
        let pad = 0.04 * (xmax - xmin) + 0.5 * pic.per_metre;
        let plot_w = f64::from(WIDTH) - f64::from(LEFT + RIGHT);
        let scale = (plot_w / (xmax - xmin + 2.0 * pad)).min(MAX_PX_PER_M / pic.per_metre);
        let mid = 0.5 * (xmin + xmax);
        let x0 = mid - 0.5 * plot_w / scale;
        let (zmin, zmax) = (lo(&zs), hi(&zs));
        // the band above the vehicle only when a body's label does not fit in its box
        let all_inside = pic.bodies.iter().all(|b| {
            let (hx, hz) = (
                (b.half.0 * scale).round() as i32,
                (b.half.1 * scale).round() as i32,
            );
            let bx = Rect {
                x0: -hx,
                y0: -hz,
                x1: hx,
                y1: hz,
            };
            !inside_box((0, 0), body_block(b).size, &bx).is_empty()
        });
        let top_band = if all_inside { 24.0 } else { TOP_BAND };
        let y0 = zmin - BOTTOM_BAND / scale;
        let plot_h = ((zmax - y0) * scale + top_band).round() as i32;
        Scene {
            pic,
            scale,
            x0,
            y1: y0 + f64::from(plot_h) / scale,
            y0,
            plot_h,
        }
    }

    /// Image size (px).
    pub(super) fn size(&self) -> (u32, u32) {
        (
            WIDTH,
            (TITLE_H + self.plot_h + X_AXIS_H + LEGEND_H).max(200) as u32,
        )
    }

    /// The pixel of a point (station, height).
    fn px(&self, (x, z): (f64, f64)) -> (i32, i32) {
        (
            LEFT + ((x - self.x0) * self.scale).round() as i32,
            TITLE_H + ((self.y1 - z) * self.scale).round() as i32,
        )
    }

    /// The plot area (px).
    fn plot(&self) -> Rect {
        Rect {
            x0: LEFT,
            y0: TITLE_H,
            x1: WIDTH as i32 - RIGHT,
            y1: TITLE_H + self.plot_h,
        }
    }
}

/// Draws the scene on `root`.
pub(super) fn draw<DB: DrawingBackend>(s: &Scene<'_>, root: &DrawingArea<DB, Shift>) -> Res {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let pic = s.pic;
    root.fill(&WHITE).map_err(e)?;
    root.draw(&Text::new(
        pic.title.clone(),
        (WIDTH as i32 / 2, 8),
        (FAMILY, 20)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Top)),
    ))
    .map_err(e)?;
    root.draw(&Text::new(
        pic.subtitle.clone(),
        (WIDTH as i32 / 2, 36),
        (FAMILY, 13)
            .into_font()
            .color(&RGBColor(70, 70, 70))
            .pos(Pos::new(HPos::Center, VPos::Top)),
    ))
    .map_err(e)?;
    // axes and grid, on the area whose plotting part is the plot
    let (_, below_title) = root.split_vertically(TITLE_H as u32);
    let (chart_area, _) = below_title.split_vertically((s.plot_h + X_AXIS_H) as u32);
    let plot = s.plot();
    let x1 = s.x0 + f64::from(plot.x1 - plot.x0) / s.scale;
    let mut chart = ChartBuilder::on(&chart_area)
        .margin_left(AXIS_MARGIN as u32)
        .margin_right(RIGHT as u32)
        .x_label_area_size(X_AXIS_H as u32)
        .y_label_area_size((LEFT - AXIS_MARGIN) as u32)
        .build_cartesian_2d(s.x0..x1, s.y0..s.y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(format!(
            "station ahead of the vehicle's origin [{}]",
            pic.unit
        ))
        .y_desc(format!("height above rail [{}]", pic.unit))
        .label_style((FAMILY, 13).into_font().color(&BLACK))
        .axis_desc_style((FAMILY, 14).into_font().color(&BLACK))
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(232, 232, 232))
        .x_labels(16)
        .y_labels(8)
        .y_label_formatter(&|v| {
            if *v < -1e-9 {
                String::new()
            } else {
                super::picture::sig(*v, 4)
            }
        })
        .x_label_formatter(&|v| super::picture::sig(*v, 4))
        .draw()
        .map_err(e)?;
    // the rail
    let (rl, ry) = s.px((s.x0, 0.0));
    root.draw(&PathElement::new(
        vec![(rl, ry), (plot.x1, ry)],
        ShapeStyle::from(&RGBColor(60, 60, 60)).stroke_width(3),
    ))
    .map_err(e)?;
    root.draw(&Text::new(
        "top of rail".to_string(),
        (rl + 6, ry - 4),
        (FAMILY, 12)
            .into_font()
            .color(&RGBColor(60, 60, 60))
            .pos(Pos::new(HPos::Left, VPos::Bottom)),
    ))
    .map_err(e)?;
    let mut placer = Placer {
        placed: Vec::new(),
        bounds: Rect {
            x0: plot.x0 + 2,
            y0: plot.y0 + 2,
            x1: plot.x1 - 2,
            y1: plot.y1 - 2,
        },
    };
    // the rail's label stays readable
    placer.block(Rect::at(rl, ry - 20, (80, 20)));
    // bodies
    let mut boxes = Vec::new();
    for b in &pic.bodies {
        let c = role_colour(b.role);
        let tl = s.px((b.centre.0 - b.half.0, b.centre.1 + b.half.1));
        let br = s.px((b.centre.0 + b.half.0, b.centre.1 - b.half.1));
        root.draw(&Rectangle::new([tl, br], c.mix(0.13).filled()))
            .map_err(e)?;
        root.draw(&Rectangle::new(
            [tl, br],
            ShapeStyle::from(&c).stroke_width(2),
        ))
        .map_err(e)?;
        boxes.push(Rect {
            x0: tl.0,
            y0: tl.1,
            x1: br.0,
            y1: br.1,
        });
    }
    // wheelsets
    for w in &pic.wheels {
        let c = s.px(w.centre);
        let r = (w.radius * s.scale).round() as i32;
        let grey = RGBColor(50, 50, 50);
        root.draw(&Circle::new(c, r, grey.mix(0.08).filled()))
            .map_err(e)?;
        root.draw(&Circle::new(c, r, ShapeStyle::from(&grey).stroke_width(2)))
            .map_err(e)?;
        for (dx, dy) in [(6, 0), (0, 6)] {
            root.draw(&PathElement::new(
                vec![(c.0 - dx, c.1 - dy), (c.0 + dx, c.1 + dy)],
                ShapeStyle::from(&grey).stroke_width(1),
            ))
            .map_err(e)?;
        }
    }
    // elements
    for l in &pic.links {
        let colour = kind_colour(l.kind);
        let pts: Vec<(i32, i32)> = l.points.iter().map(|p| s.px(*p)).collect();
        let style = ShapeStyle::from(&colour).stroke_width(2);
        if l.markers {
            root.draw(&PathElement::new(pts.clone(), style))
                .map_err(e)?;
        } else {
            root.draw(&DashedPathElement::new(pts.clone(), 7, 5, style))
                .map_err(e)?;
        }
        if l.markers {
            for p in &pts {
                root.draw(&Circle::new(*p, 3, colour.filled())).map_err(e)?;
                placer.block(Rect::at(p.0 - 3, p.1 - 3, (6, 6)));
            }
        }
    }
    // centres of mass
    for b in &pic.bodies {
        let c = s.px(b.centre);
        root.draw(&Circle::new(c, 5, BLACK.filled())).map_err(e)?;
        root.draw(&Circle::new(c, 2, WHITE.filled())).map_err(e)?;
        placer.block(Rect::at(c.0 - 5, c.1 - 5, (10, 10)));
    }
    // body labels: in the box above or below the centre, else in the band above the vehicle
    for (b, bx) in pic.bodies.iter().zip(&boxes) {
        let blk = body_block(b);
        let (w, h) = blk.size;
        let c = s.px(b.centre);
        let mut cands = inside_box(c, blk.size, bx);
        for row in 0..4 {
            let y = plot.y0 + 6 + row * (h + 6);
            for dx in [0, w / 2 + 8, -(w / 2 + 8), w + 16, -(w + 16)] {
                cands.push(Rect::at(c.0 - w / 2 + dx, y, (w, h)));
            }
        }
        let r = placer.place(&cands);
        if !r.inside(bx) {
            leader(root, c, r)?;
        }
        draw_block(root, &blk, r)?;
    }
    // wheelset labels, in rows below the rail
    for wl in &pic.wheels {
        let blk = block(&wl.lines, 12, 11, RGBColor(30, 30, 30));
        let (w, h) = blk.size;
        let c = s.px(wl.centre);
        let foot = s.px((wl.centre.0, 0.0));
        let mut cands = Vec::new();
        for row in 0..3 {
            let y = ry + 6 + row * (h + 4);
            for dx in [0, w / 2 + 6, -(w / 2 + 6)] {
                cands.push(Rect::at(c.0 - w / 2 + dx, y, (w, h)));
            }
        }
        let r = placer.place(&cands);
        if r.y0 > ry + 8 || (r.x0 + r.x1) / 2 != c.0 {
            leader(root, foot, r)?;
        }
        draw_block(root, &blk, r)?;
    }
    // element labels, near the middle of their lines
    for l in &pic.links {
        let colour = kind_colour(l.kind);
        let blk = block(std::slice::from_ref(&l.label), 11, 11, colour);
        let pts: Vec<(i32, i32)> = l.points.iter().map(|p| s.px(*p)).collect();
        let anchor = match pts.as_slice() {
            [] => continue,
            [p] => *p,
            [a, b, ..] => ((a.0 + b.0) / 2, (a.1 + b.1) / 2),
        };
        let r = placer.place(&around(anchor, blk.size));
        leader(root, anchor, r)?;
        draw_block(root, &blk, r)?;
    }
    legend(s, root)
}

/// The legend below the station axis: element kinds (with counts) and body roles.
fn legend<DB: DrawingBackend>(s: &Scene<'_>, root: &DrawingArea<DB, Shift>) -> Res {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let pic = s.pic;
    let top = TITLE_H + s.plot_h + X_AXIS_H + 6;
    let font = |c: RGBColor| {
        (FAMILY, 13)
            .into_font()
            .color(&c)
            .pos(Pos::new(HPos::Left, VPos::Center))
    };
    let text_w = |t: &str| {
        (FAMILY, 13)
            .into_font()
            .box_size(t)
            .map(|(w, _)| w as i32)
            .unwrap_or(7 * t.len() as i32)
    };
    // row 1: elements
    let y = top + 10;
    let mut x = LEFT;
    let head = "Elements:".to_string();
    root.draw(&Text::new(head.clone(), (x, y), font(BLACK)))
        .map_err(e)?;
    x += text_w(&head) + 12;
    for (kind, n) in &pic.kinds {
        let c = kind_colour(kind);
        root.draw(&PathElement::new(
            vec![(x, y), (x + 26, y)],
            ShapeStyle::from(&c).stroke_width(3),
        ))
        .map_err(e)?;
        let t = format!("{kind} ({n})");
        root.draw(&Text::new(t.clone(), (x + 32, y), font(c)))
            .map_err(e)?;
        x += 32 + text_w(&t) + 18;
    }
    if pic.links.iter().any(|l| !l.markers) {
        let grey = RGBColor(80, 80, 80);
        root.draw(&DashedPathElement::new(
            vec![(x, y), (x + 26, y)],
            7,
            5,
            ShapeStyle::from(&grey).stroke_width(2),
        ))
        .map_err(e)?;
        let t = "dashed: acts between the bodies' centres (no markers)".to_string();
        root.draw(&Text::new(t, (x + 32, y), font(grey)))
            .map_err(e)?;
    }
    // row 2: bodies and wheelsets
    let y = top + 34;
    let mut x = LEFT;
    let head = "Bodies:".to_string();
    root.draw(&Text::new(head.clone(), (x, y), font(BLACK)))
        .map_err(e)?;
    x += text_w(&head) + 12;
    for role in &pic.roles {
        let c = role_colour(role);
        root.draw(&Rectangle::new(
            [(x, y - 7), (x + 26, y + 7)],
            c.mix(0.13).filled(),
        ))
        .map_err(e)?;
        root.draw(&Rectangle::new(
            [(x, y - 7), (x + 26, y + 7)],
            ShapeStyle::from(&c).stroke_width(2),
        ))
        .map_err(e)?;
        root.draw(&Text::new(role.to_string(), (x + 32, y), font(BLACK)))
            .map_err(e)?;
        x += 32 + text_w(role) + 18;
    }
    root.draw(&Circle::new((x + 6, y), 5, BLACK.filled()))
        .map_err(e)?;
    root.draw(&Circle::new((x + 6, y), 2, WHITE.filled()))
        .map_err(e)?;
    let t = "centre of mass (a box spans the markers on its body)".to_string();
    root.draw(&Text::new(t.clone(), (x + 18, y), font(BLACK)))
        .map_err(e)?;
    x += 18 + text_w(&t) + 18;
    root.draw(&Circle::new(
        (x + 8, y),
        7,
        ShapeStyle::from(&RGBColor(50, 50, 50)).stroke_width(2),
    ))
    .map_err(e)?;
    let t = "wheelset: a circle of its nominal rolling radius".to_string();
    root.draw(&Text::new(t, (x + 22, y), font(BLACK)))
        .map_err(e)?;
    Ok(())
}
