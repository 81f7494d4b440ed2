//! Figures of stacked line-plot panels, rendered to PNG and SVG with plotters.
//!
//! Text uses DejaVu Sans, embedded in the program (`assets/fonts/`, Bitstream Vera licence)
//! and registered with plotters' `ab_glyph` font backend, so rendering needs no fontconfig and
//! no installed font.

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::OutputError;

/// DejaVu Sans 2.37 (see `assets/fonts/LICENSE-DejaVu.txt`).
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// Family name under which the font is registered (plotters' name for `FontFamily::SansSerif`).
pub(crate) const FAMILY: &str = "sans-serif";

/// Registers the embedded font with plotters (once per process); every drawing calls this
/// before it writes text.
pub(crate) fn register_font() -> Result<(), String> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE
        .get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok {
        Ok(())
    } else {
        Err("the embedded DejaVu Sans font could not be loaded".to_string())
    }
}

/// A colour, 8 bits per channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    fn plotters(self) -> RGBColor {
        RGBColor(self.0, self.1, self.2)
    }
}

/// Line colours used in order for series without an explicit colour (Tableau 10).
const SERIES_COLOURS: [Rgb; 10] = [
    Rgb(31, 119, 180),
    Rgb(255, 127, 14),
    Rgb(44, 160, 44),
    Rgb(214, 39, 40),
    Rgb(148, 103, 189),
    Rgb(140, 86, 75),
    Rgb(227, 119, 194),
    Rgb(127, 127, 127),
    Rgb(188, 189, 34),
    Rgb(23, 190, 207),
];

/// Fill colours used in order for spans without an explicit colour (light, distinguishable
/// behind lines).
const SPAN_COLOURS: [Rgb; 4] = [
    Rgb(232, 232, 232),
    Rgb(214, 230, 245),
    Rgb(253, 228, 200),
    Rgb(220, 240, 215),
];

/// One named line of (x, y) points, in display units.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Name shown in the legend.
    pub name: String,
    /// Points in order of drawing; all coordinates must be finite.
    pub points: Vec<(f64, f64)>,
    /// Line colour; `None` takes the next colour of the palette.
    pub colour: Option<Rgb>,
    /// Draw the points as filled circles without a connecting line (a scatter plot).
    pub markers_only: bool,
    /// Labels written beside the points, one per point in order (may be shorter than
    /// `points`; points without a label get none).
    pub point_labels: Vec<String>,
}

/// A vertical line at `x` with a label (an event: flange contact, spiral start...).
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Position on the x axis.
    pub x: f64,
    /// Label written beside the line, near the bottom of the plot.
    pub label: String,
}

/// A shaded band between `x0` and `x1` with a label (a track section: tangent, spiral,
/// curve).
#[derive(Debug, Clone, PartialEq)]
pub struct Span {
    /// Start on the x axis.
    pub x0: f64,
    /// End on the x axis (greater than `x0`).
    pub x1: f64,
    /// Label written at the top of the band.
    pub label: String,
    /// Fill colour; `None` takes the next light colour of the palette.
    pub colour: Option<Rgb>,
}

/// One plot: title, axis labels (which should name their units, e.g. `"time [s]"`), line
/// series with a legend, markers and spans.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Title above the plot.
    pub title: String,
    /// Label of the x axis, with unit.
    pub x_label: String,
    /// Label of the y axis, with unit.
    pub y_label: String,
    /// Lines.
    pub series: Vec<Series>,
    /// Vertical marker lines.
    pub markers: Vec<Marker>,
    /// Shaded bands.
    pub spans: Vec<Span>,
    /// Fixed y range; `None` fits the data with a 5 % margin.
    pub y_range: Option<(f64, f64)>,
    /// Logarithmic x axis (see [`Panel::log_x`]).
    pub log_x: bool,
    /// Logarithmic y axis (see [`Panel::log_y`]).
    pub log_y: bool,
}

impl Panel {
    /// An empty panel.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Panel {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            markers: Vec::new(),
            spans: Vec::new(),
            y_range: None,
            log_x: false,
            log_y: false,
        }
    }

    /// Adds a line series.
    pub fn series(mut self, name: impl Into<String>, points: Vec<(f64, f64)>) -> Panel {
        self.series.push(Series {
            name: name.into(),
            points,
            colour: None,
            markers_only: false,
            point_labels: Vec::new(),
        });
        self
    }

    /// Adds a line series from separate x and y slices (the shorter length is used).
    pub fn series_xy(self, name: impl Into<String>, x: &[f64], y: &[f64]) -> Panel {
        let pts = x.iter().copied().zip(y.iter().copied()).collect();
        self.series(name, pts)
    }

    /// Adds a line series with a given colour.
    pub fn series_coloured(
        mut self,
        name: impl Into<String>,
        points: Vec<(f64, f64)>,
        colour: Rgb,
    ) -> Panel {
        self.series.push(Series {
            name: name.into(),
            points,
            colour: Some(colour),
            markers_only: false,
            point_labels: Vec::new(),
        });
        self
    }

    /// Adds a scatter series: filled circles at `points` without a line, each with the label
    /// of the same index in `labels` written beside it (missing labels are left out).
    pub fn points(
        mut self,
        name: impl Into<String>,
        points: Vec<(f64, f64)>,
        labels: Vec<String>,
    ) -> Panel {
        self.series.push(Series {
            name: name.into(),
            points,
            colour: None,
            markers_only: true,
            point_labels: labels,
        });
        self
    }

    /// Logarithmic (base 10) x axis: every x coordinate (points, markers, spans) must then be
    /// positive.
    pub fn log_x(mut self) -> Panel {
        self.log_x = true;
        self
    }

    /// Logarithmic (base 10) y axis: every y coordinate (points, a fixed range) must then be
    /// positive.
    pub fn log_y(mut self) -> Panel {
        self.log_y = true;
        self
    }

    /// Adds a vertical marker line.
    pub fn marker(mut self, x: f64, label: impl Into<String>) -> Panel {
        self.markers.push(Marker {
            x,
            label: label.into(),
        });
        self
    }

    /// Adds a shaded span.
    pub fn span(mut self, x0: f64, x1: f64, label: impl Into<String>) -> Panel {
        self.spans.push(Span {
            x0,
            x1,
            label: label.into(),
            colour: None,
        });
        self
    }

    /// Fixes the y range.
    pub fn y_range(mut self, lo: f64, hi: f64) -> Panel {
        self.y_range = Some((lo, hi));
        self
    }
}

/// A figure: optional title and one or more vertically stacked panels. Spans and markers
/// given to the figure are drawn in every panel (track sections against time or distance).
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title above all panels.
    pub title: Option<String>,
    /// Panels, top to bottom.
    pub panels: Vec<Panel>,
    /// Spans drawn in every panel.
    pub spans: Vec<Span>,
    /// Markers drawn in every panel.
    pub markers: Vec<Marker>,
    /// Image width in pixels.
    pub width: u32,
    /// Height of one panel in pixels.
    pub panel_height: u32,
    /// Whether all panels use the same x range (the union of their data).
    pub shared_x: bool,
}

/// Height of the figure title band, in pixels.
const TITLE_HEIGHT: u32 = 44;
/// Smallest width of the legend column at the right of each panel, in pixels; it widens to
/// the longest series name of the figure (up to two fifths of the image).
const LEGEND_WIDTH: u32 = 190;
/// Legend pixels per character of a series name (14 px sans-serif, generous).
const LEGEND_CHAR_WIDTH: u32 = 8;

impl Figure {
    /// An empty figure, 1100 px wide with 330 px per panel and a shared x axis.
    pub fn new(title: impl Into<String>) -> Figure {
        let title = title.into();
        Figure {
            title: (!title.is_empty()).then_some(title),
            panels: Vec::new(),
            spans: Vec::new(),
            markers: Vec::new(),
            width: 1100,
            panel_height: 330,
            shared_x: true,
        }
    }

    /// Adds a panel below the existing ones.
    pub fn panel(mut self, panel: Panel) -> Figure {
        self.panels.push(panel);
        self
    }

    /// Adds a span drawn in every panel.
    pub fn span(mut self, x0: f64, x1: f64, label: impl Into<String>) -> Figure {
        self.spans.push(Span {
            x0,
            x1,
            label: label.into(),
            colour: None,
        });
        self
    }

    /// Adds a marker drawn in every panel.
    pub fn marker(mut self, x: f64, label: impl Into<String>) -> Figure {
        self.markers.push(Marker {
            x,
            label: label.into(),
        });
        self
    }

    /// Sets the image size: width and height of one panel, in pixels.
    pub fn size(mut self, width: u32, panel_height: u32) -> Figure {
        self.width = width;
        self.panel_height = panel_height;
        self
    }

    /// Image size in pixels (width, height).
    pub fn pixel_size(&self) -> (u32, u32) {
        let title = if self.title.is_some() {
            TITLE_HEIGHT
        } else {
            0
        };
        (
            self.width,
            title + self.panel_height * self.panels.len().max(1) as u32,
        )
    }

    /// Renders the figure to a PNG file. The path must end in `.png` (the encoder is chosen
    /// by extension).
    pub fn render_png(&self, path: &Path) -> Result<(), OutputError> {
        let err = |message: String| OutputError::Plot {
            path: path.to_path_buf(),
            message,
        };
        self.validate().map_err(err)?;
        register_font().map_err(err)?;
        let root = BitMapBackend::new(path, self.pixel_size()).into_drawing_area();
        self.draw(&root).map_err(err)?;
        root.present().map_err(|e| err(e.to_string()))?;
        Ok(())
    }

    /// Renders the figure to an SVG string.
    pub fn to_svg_string(&self) -> Result<String, OutputError> {
        let err = |message: String| OutputError::Plot {
            path: "<svg>".into(),
            message,
        };
        self.validate().map_err(err)?;
        register_font().map_err(err)?;
        let mut buf = String::new();
        {
            let root = SVGBackend::with_string(&mut buf, self.pixel_size()).into_drawing_area();
            self.draw(&root).map_err(err)?;
            root.present().map_err(|e| err(e.to_string()))?;
        }
        Ok(buf)
    }

    /// Renders the figure to an SVG file.
    pub fn render_svg(&self, path: &Path) -> Result<(), OutputError> {
        let svg = self.to_svg_string().map_err(|e| match e {
            OutputError::Plot { message, .. } => OutputError::Plot {
                path: path.to_path_buf(),
                message,
            },
            other => other,
        })?;
        std::fs::write(path, svg).map_err(|e| OutputError::io("write", path, e))
    }

    /// Checks that the figure can be drawn: at least one panel, finite coordinates,
    /// well-ordered spans and ranges, a sensible size.
    fn validate(&self) -> Result<(), String> {
        if self.panels.is_empty() {
            return Err("the figure has no panel".into());
        }
        if self.width < 400
            || self.panel_height < 150
            || self.width > 10_000
            || self.panel_height > 10_000
        {
            return Err(format!(
                "image size {}x{} per panel is outside 400..10000 x 150..10000 px",
                self.width, self.panel_height
            ));
        }
        let check_spans = |spans: &[Span], owner: &str| -> Result<(), String> {
            for s in spans {
                if !(s.x0.is_finite() && s.x1.is_finite() && s.x0 < s.x1) {
                    return Err(format!(
                        "{owner}: span {:?} needs finite x0 < x1, got {}..{}",
                        s.label, s.x0, s.x1
                    ));
                }
            }
            Ok(())
        };
        let check_markers = |markers: &[Marker], owner: &str| -> Result<(), String> {
            for m in markers {
                if !m.x.is_finite() {
                    return Err(format!(
                        "{owner}: marker {:?} at {} is not finite",
                        m.label, m.x
                    ));
                }
            }
            Ok(())
        };
        check_spans(&self.spans, "figure")?;
        check_markers(&self.markers, "figure")?;
        for p in &self.panels {
            let owner = format!("panel {:?}", p.title);
            check_spans(&p.spans, &owner)?;
            check_markers(&p.markers, &owner)?;
            for s in &p.series {
                if let Some(i) = s
                    .points
                    .iter()
                    .position(|(x, y)| !(x.is_finite() && y.is_finite()))
                {
                    return Err(format!(
                        "{owner}: series {:?} point {i} {:?} is not finite",
                        s.name, s.points[i]
                    ));
                }
            }
            if let Some((lo, hi)) = p.y_range {
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(format!("{owner}: y range {lo}..{hi} needs finite lo < hi"));
                }
            }
        }
        Ok(())
    }

    /// The x range of one panel's data (series first; spans and markers if there is none).
    fn data_x_range(&self, p: &Panel) -> Option<(f64, f64)> {
        let xs = p.series.iter().flat_map(|s| s.points.iter().map(|pt| pt.0));
        let r = min_max(xs);
        r.or_else(|| {
            let xs = p
                .spans
                .iter()
                .chain(&self.spans)
                .flat_map(|s| [s.x0, s.x1])
                .chain(p.markers.iter().chain(&self.markers).map(|m| m.x));
            min_max(xs)
        })
    }

    /// A copy of the figure in which the coordinates of every panel with a logarithmic axis
    /// are replaced by their base-10 logarithms (the panel keeps its flag, which then only
    /// selects the tick labels `10^v`). Figure-level spans and markers are moved into each
    /// panel so that they can be transformed per panel. Fails on a non-positive coordinate of
    /// a logarithmic axis.
    fn log_transformed(&self) -> Result<Figure, String> {
        if !self.panels.iter().any(|p| p.log_x || p.log_y) {
            return Ok(self.clone());
        }
        let lg = |v: f64, what: &str, owner: &str| -> Result<f64, String> {
            if v > 0.0 && v.is_finite() {
                Ok(v.log10())
            } else {
                Err(format!(
                    "{owner}: {what} {v} is not positive, so it cannot be drawn on a logarithmic axis"
                ))
            }
        };
        let mut out = self.clone();
        out.spans.clear();
        out.markers.clear();
        for p in &mut out.panels {
            p.spans.extend(self.spans.iter().cloned());
            p.markers.extend(self.markers.iter().cloned());
            let owner = format!("panel {:?}", p.title);
            if p.log_x {
                for s in &mut p.series {
                    for pt in &mut s.points {
                        pt.0 = lg(pt.0, "x", &owner)?;
                    }
                }
                for s in &mut p.spans {
                    s.x0 = lg(s.x0, "span start", &owner)?;
                    s.x1 = lg(s.x1, "span end", &owner)?;
                }
                for m in &mut p.markers {
                    m.x = lg(m.x, "marker", &owner)?;
                }
            }
            if p.log_y {
                for s in &mut p.series {
                    for pt in &mut s.points {
                        pt.1 = lg(pt.1, "y", &owner)?;
                    }
                }
                if let Some((lo, hi)) = p.y_range {
                    p.y_range = Some((lg(lo, "y range", &owner)?, lg(hi, "y range", &owner)?));
                }
            }
        }
        Ok(out)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        self.log_transformed()?.draw_linear(root)
    }

    fn draw_linear<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let body = if let Some(title) = &self.title {
            let (top, rest) = root.split_vertically(TITLE_HEIGHT);
            let (w, h) = top.dim_in_pixel();
            top.draw(&Text::new(
                title.clone(),
                (w as i32 / 2, h as i32 / 2 + 2),
                (FAMILY, 22)
                    .into_font()
                    .color(&BLACK)
                    .pos(Pos::new(HPos::Center, VPos::Center)),
            ))
            .map_err(e)?;
            rest
        } else {
            root.clone()
        };
        let shared = if self.shared_x {
            min_max(
                self.panels
                    .iter()
                    .filter_map(|p| self.data_x_range(p))
                    .flat_map(|(a, b)| [a, b]),
            )
        } else {
            None
        };
        let areas = body.split_evenly((self.panels.len(), 1));
        // one legend width for all panels, so that their x axes line up
        let longest = self
            .panels
            .iter()
            .flat_map(|p| p.series.iter().map(|s| s.name.chars().count()))
            .max()
            .unwrap_or(0) as u32;
        let legend_width = (48 + LEGEND_CHAR_WIDTH * longest)
            .min(self.width * 2 / 5)
            .max(LEGEND_WIDTH);
        for (panel, area) in self.panels.iter().zip(areas) {
            let x = shared
                .or_else(|| self.data_x_range(panel))
                .unwrap_or((0.0, 1.0));
            // scatter panels get a margin so that the outermost points and labels show
            let margin = if panel.series.iter().any(|s| s.markers_only) {
                0.06
            } else {
                0.0
            };
            self.draw_panel(panel, &area, widen(x, margin), legend_width)?;
        }
        Ok(())
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        p: &Panel,
        area: &DrawingArea<DB, Shift>,
        (x0, x1): (f64, f64),
        legend_width: u32,
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let (w, _) = area.dim_in_pixel();
        let (plot_area, legend_area) = area.split_horizontally(w.saturating_sub(legend_width));

        // y range: fixed, or the data of the points inside the x range, with a 5 % margin.
        let (y0, y1) = match p.y_range {
            Some(r) => r,
            None => {
                let ys = p
                    .series
                    .iter()
                    .flat_map(|s| s.points.iter())
                    .filter(|(x, _)| *x >= x0 && *x <= x1)
                    .map(|pt| pt.1);
                widen(min_max(ys).unwrap_or((-1.0, 1.0)), 0.05)
            }
        };

        let mut chart = ChartBuilder::on(&plot_area)
            .caption(&p.title, (FAMILY, 18).into_font().color(&BLACK))
            .margin_top(6)
            .margin_left(10)
            .margin_right(14)
            .margin_bottom(4)
            .x_label_area_size(48)
            .y_label_area_size(76)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;

        // Spans behind everything.
        let spans: Vec<(&Span, RGBColor, f64, f64)> = self
            .spans
            .iter()
            .chain(&p.spans)
            .enumerate()
            .map(|(i, s)| {
                let c = s.colour.unwrap_or(SPAN_COLOURS[i % SPAN_COLOURS.len()]);
                (s, c.plotters(), s.x0.max(x0), s.x1.min(x1))
            })
            .filter(|(_, _, a, b)| a < b)
            .collect();
        for (_, c, a, b) in &spans {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(*a, y0), (*b, y1)],
                    c.filled(),
                )))
                .map_err(e)?;
        }

        // Grid, axes and labels over the spans (so the grid stays visible).
        chart
            .configure_mesh()
            .x_desc(&p.x_label)
            .y_desc(&p.y_label)
            .label_style((FAMILY, 13).into_font().color(&BLACK))
            .axis_desc_style((FAMILY, 15).into_font().color(&BLACK))
            .light_line_style(TRANSPARENT)
            .bold_line_style(RGBColor(200, 200, 200))
            .x_labels(10)
            .y_labels(8)
            .x_label_formatter(&|v| if p.log_x { tick_log(*v) } else { tick(*v) })
            .y_label_formatter(&|v| if p.log_y { tick_log(*v) } else { tick(*v) })
            .draw()
            .map_err(e)?;

        // Span labels at the top of each band.
        for (s, _, a, b) in &spans {
            let label = EmptyElement::at(((a + b) / 2.0, y1))
                + Text::new(
                    s.label.clone(),
                    (0, 4),
                    (FAMILY, 13)
                        .into_font()
                        .color(&RGBColor(70, 70, 70))
                        .pos(Pos::new(HPos::Center, VPos::Top)),
                );
            chart.plotting_area().draw(&label).map_err(e)?;
        }

        // Markers: dashed vertical lines with a label near the bottom. Labels of markers
        // closer than 150 px to the previous one go one row higher, so that they don't overlap.
        let mut markers: Vec<&Marker> = self
            .markers
            .iter()
            .chain(&p.markers)
            .filter(|m| m.x >= x0 && m.x <= x1)
            .collect();
        markers.sort_by(|a, b| a.x.total_cmp(&b.x));
        let (plot_w, _) = chart.plotting_area().dim_in_pixel();
        let px_per_x = f64::from(plot_w) / (x1 - x0);
        let mut row = 0;
        let mut last_x = f64::NEG_INFINITY;
        for m in markers {
            row = if (m.x - last_x) * px_per_x < 150.0 {
                row + 1
            } else {
                0
            };
            last_x = m.x;
            chart
                .draw_series(std::iter::once(DashedPathElement::new(
                    vec![(m.x, y0), (m.x, y1)],
                    6,
                    4,
                    ShapeStyle::from(&RGBColor(90, 90, 90)).stroke_width(1),
                )))
                .map_err(e)?;
            let label = EmptyElement::at((m.x, y0))
                + Text::new(
                    m.label.clone(),
                    (4, -4 - 16 * (row % 4)),
                    (FAMILY, 12)
                        .into_font()
                        .color(&RGBColor(60, 60, 60))
                        .pos(Pos::new(HPos::Left, VPos::Bottom)),
                );
            chart.plotting_area().draw(&label).map_err(e)?;
        }

        // Series.
        let mut colours = Vec::with_capacity(p.series.len());
        for (i, s) in p.series.iter().enumerate() {
            let c = s.colour.unwrap_or(SERIES_COLOURS[i % SERIES_COLOURS.len()]);
            colours.push(c);
            if s.markers_only {
                chart
                    .draw_series(
                        s.points
                            .iter()
                            .map(|pt| Circle::new(*pt, 5, c.plotters().filled())),
                    )
                    .map_err(e)?;
            } else {
                chart
                    .draw_series(LineSeries::new(
                        s.points.iter().copied(),
                        ShapeStyle::from(&c.plotters()).stroke_width(2),
                    ))
                    .map_err(e)?;
            }
            for (pt, label) in s.points.iter().zip(&s.point_labels) {
                // labels of points in the right part of the plot go to their left
                let right = (pt.0 - x0) > 0.55 * (x1 - x0);
                let (dx, h) = if right {
                    (-8, HPos::Right)
                } else {
                    (8, HPos::Left)
                };
                let text = EmptyElement::at(*pt)
                    + Text::new(
                        label.clone(),
                        (dx, -6),
                        (FAMILY, 12)
                            .into_font()
                            .color(&RGBColor(40, 40, 40))
                            .pos(Pos::new(h, VPos::Bottom)),
                    );
                chart.plotting_area().draw(&text).map_err(e)?;
            }
        }

        // Legend, in its own column at the right, aligned with the top of the plot.
        let top = 34;
        let row = 22;
        for (i, (s, c)) in p.series.iter().zip(&colours).enumerate() {
            let y = top + row * i as i32;
            if s.markers_only {
                legend_area
                    .draw(&Circle::new((20, y), 5, c.plotters().filled()))
                    .map_err(e)?;
            } else {
                legend_area
                    .draw(&PathElement::new(
                        vec![(6, y), (34, y)],
                        ShapeStyle::from(&c.plotters()).stroke_width(3),
                    ))
                    .map_err(e)?;
            }
            legend_area
                .draw(&Text::new(
                    s.name.clone(),
                    (42, y),
                    (FAMILY, 14)
                        .into_font()
                        .color(&BLACK)
                        .pos(Pos::new(HPos::Left, VPos::Center)),
                ))
                .map_err(e)?;
        }
        Ok(())
    }
}

/// Minimum and maximum of finite values, `None` if there is none.
fn min_max(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

/// Widens a range by `margin` of its width on each side; a degenerate range (all values
/// equal) is opened to ±max(1e-9, 10 % of |value|) so that the axis can be drawn.
fn widen((lo, hi): (f64, f64), margin: f64) -> (f64, f64) {
    let d = hi - lo;
    if d > 0.0 {
        (lo - margin * d, hi + margin * d)
    } else {
        let h = (0.1 * lo.abs()).max(1e-9);
        (lo - h, hi + h)
    }
}

/// Tick label: up to 6 significant digits, no trailing zeros, exponent form for very small
/// or large magnitudes.
fn tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || a < 1e-12 {
        return "0".into();
    }
    if !(1e-3..1e6).contains(&a) {
        let s = format!("{v:.3e}");
        return match s.split_once('e') {
            Some((m, x)) => format!("{}e{x}", trim_zeros(m)),
            None => s,
        };
    }
    let decimals = (5 - a.log10().floor() as i32).clamp(0, 8) as usize;
    trim_zeros(&format!("{v:.decimals$}")).to_string()
}

/// Tick label of a logarithmic axis at exponent `v`: the value `10^v` rounded to 2
/// significant digits (the tick sits at `10^v` exactly; the label is within 5 % of it),
/// exponent form outside 1e-3..1e6.
fn tick_log(v: f64) -> String {
    let x = 10f64.powf(v);
    let a = x.abs();
    if !(1e-3..1e6).contains(&a) {
        let s = format!("{x:.1e}");
        return match s.split_once('e') {
            Some((m, e)) => format!("{}e{e}", trim_zeros(m)),
            None => s,
        };
    }
    let mag = a.log10().floor() as i32;
    let unit = 10f64.powi(mag - 1);
    let rounded = (x / unit).round() * unit;
    let decimals = (1 - mag).clamp(0, 8) as usize;
    trim_zeros(&format!("{rounded:.decimals$}")).to_string()
}

fn trim_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn demo() -> Figure {
        let t: Vec<f64> = (0..=200).map(|i| i as f64 * 0.05).collect();
        let y1: Vec<f64> = t.iter().map(|t| 8.0 * (1.0 - (-t / 2.0).exp())).collect();
        let y2: Vec<f64> = t
            .iter()
            .map(|t| 6.0 * (1.0 - (-t / 3.0).exp()) * (1.0 + 0.1 * (3.0 * t).sin()))
            .collect();
        let aoa: Vec<f64> = t
            .iter()
            .map(|t| 10.0 * (-t / 2.5).exp() * (2.0 * t).cos())
            .collect();
        Figure::new("Curve entry, 10 deg curve, 45 ft/s")
            .span(0.0, 2.0, "tangent")
            .span(2.0, 5.33, "spiral")
            .span(5.33, 10.0, "curve")
            .panel(
                Panel::new("Wheelset lateral displacement", "time [s]", "y_w [mm]")
                    .series_xy("leading wheelset", &t, &y1)
                    .series_xy("trailing wheelset", &t, &y2)
                    .marker(3.375, "flange contact"),
            )
            .panel(
                Panel::new("Angle of attack", "time [s]", "psi_w [mrad]").series_xy(
                    "leading wheelset",
                    &t,
                    &aoa,
                ),
            )
    }

    #[test]
    fn figure_writes_png_and_svg() {
        let dir = std::env::temp_dir().join(format!("dycurv-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fig = demo();
        let png = dir.join("demo.png");
        fig.render_png(&png).unwrap();
        let bytes = std::fs::read(&png).unwrap();
        assert!(bytes.len() > 10_000, "PNG is {} bytes", bytes.len());
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        let svg = fig.to_svg_string().unwrap();
        assert!(svg.starts_with("<svg"));
        // Every piece of text appears in the SVG: titles, axis labels, legend, span and
        // marker labels.
        for text in [
            "Curve entry",
            "Angle of attack",
            "time [s]",
            "y_w [mm]",
            "trailing wheelset",
            "spiral",
            "flange contact",
        ] {
            assert!(svg.contains(text), "SVG lacks {text:?}");
        }
        fig.render_svg(&dir.join("demo.svg")).unwrap();
        assert!(std::fs::metadata(dir.join("demo.svg")).unwrap().len() > 1000);
        if std::env::var_os("DYCURV_KEEP_TEST_PLOTS").is_none() {
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }

    #[test]
    fn invalid_figures_are_refused() {
        let empty = Figure::new("x");
        assert!(empty.to_svg_string().is_err());
        let nan =
            Figure::new("x").panel(Panel::new("p", "x", "y").series("s", vec![(0.0, f64::NAN)]));
        let msg = nan.to_svg_string().unwrap_err().to_string();
        assert!(msg.contains("\"s\"") && msg.contains("point 0"), "{msg}");
        let bad_span = Figure::new("x")
            .span(2.0, 1.0, "backwards")
            .panel(Panel::new("p", "x", "y"));
        assert!(bad_span.to_svg_string().is_err());
    }

    #[test]
    fn log_log_scatter_renders_and_refuses_non_positive_values() {
        let fig = Figure::new("Error against cost").panel(
            Panel::new("cost", "function evaluations", "peak force error [-]")
                .points(
                    "methods",
                    vec![(70_000.0, 1e-4), (4_500.0, 2e-3), (26_000.0, 5e-4)],
                    vec!["RK4".into(), "CVODE".into(), "IDA".into()],
                )
                .log_x()
                .log_y(),
        );
        let svg = fig.to_svg_string().unwrap();
        for text in ["RK4", "CVODE", "IDA", "methods", "function evaluations"] {
            assert!(svg.contains(text), "SVG lacks {text:?}");
        }
        // three data circles and one legend circle
        assert_eq!(svg.matches("<circle").count(), 4, "{svg}");
        // the x ticks span 4500..70000 on a log axis: the decade 1e4 is labelled as a value
        let texts: Vec<&str> = svg
            .split("<text")
            .skip(1)
            .filter_map(|t| {
                t.split_once('>')
                    .map(|(_, r)| r.split('<').next().unwrap_or("").trim())
            })
            .collect();
        assert!(texts.contains(&"10000"), "tick labels: {texts:?}");
        let bad = Figure::new("x").panel(
            Panel::new("p", "x", "y")
                .points("s", vec![(1.0, 0.0)], Vec::new())
                .log_y(),
        );
        let msg = bad.to_svg_string().unwrap_err().to_string();
        assert!(msg.contains("logarithmic"), "{msg}");
        assert_eq!(tick_log(2.0), "100");
        assert_eq!(tick_log(-1.5), "0.032");
        assert_eq!(tick_log(3.8), "6300");
        assert_eq!(tick_log(7.0), "1e7");
    }

    #[test]
    fn ranges_and_ticks() {
        assert_eq!(widen((0.0, 10.0), 0.05), (-0.5, 10.5));
        assert_eq!(widen((2.0, 2.0), 0.05), (1.8, 2.2));
        assert_eq!(min_max([3.0, -1.0, 2.0].into_iter()), Some((-1.0, 3.0)));
        assert_eq!(tick(0.5), "0.5");
        assert_eq!(tick(1500.0), "1500");
        assert_eq!(tick(2.5e-5), "2.5e-5");
        assert_eq!(tick(1.0e7), "1e7");
        assert_eq!(tick(-0.125), "-0.125");
    }
}
