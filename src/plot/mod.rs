//! SVG charts for design reviews: axis titles with units and SI-scaled ticks from
//! [`crate::labels`], a colour-blind-safe palette (Okabe & Ito 2008) cycled with dash patterns
//! so no two of up to 21 series look alike, legends in a column beside the plot area (never
//! over the data), lines and markers at sub-pixel precision.

pub mod axis;
pub mod figures;
pub mod svg;

pub use axis::Axis;
use axis::{range, ticks, Tick};
use svg::{text_width, Anchor, Stroke, Svg, BLACK, GRID};
pub use svg::{Colour, GREY};

use crate::error::Result;

/// The Okabe–Ito colours without yellow (too faint on white).
pub const PALETTE: [Colour; 7] = [
    Colour(0, 114, 178),
    Colour(213, 94, 0),
    Colour(0, 158, 115),
    Colour(204, 121, 167),
    Colour(86, 180, 233),
    Colour(230, 159, 0),
    Colour(0, 0, 0),
];

/// Dash patterns taken in turn once the palette is used up: solid, dashed, dotted.
const DASHES: [Option<(f64, f64)>; 3] = [None, Some((8.0, 4.0)), Some((2.0, 3.0))];

/// The colour and dash of series `i`.
pub fn style(i: usize) -> (Colour, Option<(f64, f64)>) {
    (
        PALETTE[i % PALETTE.len()],
        DASHES[(i / PALETTE.len()) % DASHES.len()],
    )
}

/// How a layer's points are drawn.
#[derive(Clone, Copy, Debug)]
pub enum Mark {
    /// Joined by a line of this width (px).
    Line(f64),
    /// Dots of this radius (px), not joined.
    Dots(f64),
    /// Dots of this radius joined by a thin line (a front).
    DotsJoined(f64),
    /// Open circles of this radius (a highlighted point).
    Rings(f64),
    /// Crosses of this half-size (a baseline).
    Crosses(f64),
}

/// One set of points drawn one way, with its legend entry when named.
#[derive(Clone, Debug)]
pub struct Layer {
    pub name: Option<String>,
    pub points: Vec<(f64, f64)>,
    pub mark: Mark,
    pub colour: Colour,
    pub dash: Option<(f64, f64)>,
    /// A text drawn at the last point (a boundary's exposure time).
    pub end_label: Option<String>,
}

impl Layer {
    /// Series `i` as a line in its palette style.
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>, i: usize) -> Layer {
        let (colour, dash) = style(i);
        Layer {
            name: Some(name.into()),
            points,
            mark: Mark::Line(2.0),
            colour,
            dash,
            end_label: None,
        }
    }

    /// Series `i` as dots in its colour.
    pub fn dots(name: impl Into<String>, points: Vec<(f64, f64)>, i: usize) -> Layer {
        Layer {
            name: Some(name.into()),
            points,
            mark: Mark::Dots(3.5),
            colour: style(i).0,
            dash: None,
            end_label: None,
        }
    }

    /// The same layer drawn with `mark`.
    pub fn with_mark(mut self, mark: Mark) -> Layer {
        self.mark = mark;
        self
    }

    /// The same layer without a legend entry.
    pub fn unnamed(mut self) -> Layer {
        self.name = None;
        self
    }
}

/// A text at a data point, offset in pixels (a knee's label).
#[derive(Clone, Debug)]
pub struct Note {
    pub at: (f64, f64),
    pub offset: (f64, f64),
    pub text: String,
}

/// One chart: two axes, its layers and notes.
#[derive(Clone, Debug)]
pub struct Panel {
    pub x: Axis,
    pub y: Axis,
    pub layers: Vec<Layer>,
    pub notes: Vec<Note>,
}

impl Panel {
    pub fn new(x: Axis, y: Axis, layers: Vec<Layer>) -> Panel {
        Panel {
            x,
            y,
            layers,
            notes: Vec::new(),
        }
    }
}

/// A titled figure of panels stacked one above the other.
#[derive(Clone, Debug)]
pub struct Figure {
    pub title: String,
    /// A second line under the title (what the marks are).
    pub subtitle: Option<String>,
    pub panels: Vec<Panel>,
    pub width: f64,
    pub panel_height: f64,
}

impl Figure {
    pub fn new(title: impl Into<String>, panels: Vec<Panel>) -> Figure {
        let n = panels.len();
        Figure {
            title: title.into(),
            subtitle: None,
            panels,
            width: 960.0,
            panel_height: if n > 1 { 300.0 } else { 540.0 },
        }
    }

    pub fn with_subtitle(mut self, s: impl Into<String>) -> Figure {
        self.subtitle = Some(s.into());
        self
    }
}

const TITLE_PX: f64 = 20.0;
const SUBTITLE_PX: f64 = 14.0;
const AXIS_TITLE_PX: f64 = 16.0;
const TICK_PX: f64 = 14.0;
const LEGEND_PX: f64 = 14.0;
/// Widest legend text before it is cut with an ellipsis (px): about 36 characters.
const LEGEND_TEXT_PX: f64 = 300.0;

/// Writes SVG text to its target, whole or not at all.
pub fn write_svg(target: &crate::output::target::Target, svg: &str) -> Result<()> {
    crate::output::target::write_atomic(target, svg.as_bytes(), "the plot")
}

/// The figure as SVG text.
pub fn render(f: &Figure) -> String {
    let header = 16.0 + TITLE_PX + f.subtitle.as_ref().map_or(0.0, |_| SUBTITLE_PX + 8.0) + 12.0;
    let height = header + f.panels.len() as f64 * f.panel_height;
    let mut s = Svg::new(f.width, height);
    let title = fit(&f.title, f.width - 24.0, TITLE_PX);
    s.text(
        f.width / 2.0,
        16.0 + TITLE_PX * 0.8,
        TITLE_PX,
        Anchor::Middle,
        &title,
        "title",
        BLACK,
        false,
    );
    if let Some(sub) = &f.subtitle {
        s.text(
            f.width / 2.0,
            16.0 + TITLE_PX + 8.0 + SUBTITLE_PX * 0.8,
            SUBTITLE_PX,
            Anchor::Middle,
            sub,
            "subtitle",
            Colour(80, 80, 80),
            false,
        );
    }
    // Stacked panels share their plot areas' left and right edges: each is laid out once on
    // scratch to find its margins, then drawn with the widest of them.
    let size = (f.width, f.panel_height);
    let margins = f.panels.iter().fold((0.0, 0.0), |(l, r), p| {
        let (pl, pr) = draw_panel(
            &mut Svg::new(f.width, height),
            p,
            (0.0, 0.0),
            size,
            (0.0, 0.0),
        );
        (f64::max(l, pl), f64::max(r, pr))
    });
    for (k, p) in f.panels.iter().enumerate() {
        draw_panel(
            &mut s,
            p,
            (0.0, header + k as f64 * f.panel_height),
            size,
            margins,
        );
    }
    s.finish()
}

/// The finite points a layer can show on these axes (positive ones on a log axis).
fn shown(p: &Panel, points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    points
        .iter()
        .copied()
        .filter(|&(x, y)| {
            x.is_finite() && y.is_finite() && (!p.x.log || x > 0.0) && (!p.y.log || y > 0.0)
        })
        .collect()
}

/// `text` cut with an ellipsis to fit `width` px at `size` px (whole subscripts kept or cut).
fn fit(text: &str, width: f64, size: f64) -> String {
    if text_width(text, size) <= width {
        return text.to_string();
    }
    let mut out: String = text.chars().collect();
    while !out.is_empty() && text_width(&format!("{out}…"), size) > width {
        out.pop();
    }
    // A subscript opened and not closed would print its brace.
    if let Some(i) = out.rfind("_{").filter(|&i| !out[i..].contains('}')) {
        out.truncate(i);
    }
    out + "…"
}

/// Legend entries: (text, layer) for the named layers, texts cut to [`LEGEND_PX`] wide.
fn legend_entries(p: &Panel) -> Vec<(String, &Layer)> {
    p.layers
        .iter()
        .filter_map(|l| {
            l.name
                .as_ref()
                .map(|n| (fit(n, LEGEND_TEXT_PX, LEGEND_PX), l))
        })
        .collect()
}

/// Pixel position along an axis of `lo..hi` mapped onto `a..b`.
fn to_px(v: f64, lo: f64, hi: f64, log: bool, a: f64, b: f64) -> f64 {
    let t = if log {
        (v.log10() - lo.log10()) / (hi.log10() - lo.log10())
    } else {
        (v - lo) / (hi - lo)
    };
    a + t * (b - a)
}

/// Every other tick, as many times as needed for labels `gap` px apart at least.
fn thin(ticks: Vec<Tick>, px: impl Fn(f64) -> f64, gap: impl Fn(&Tick, &Tick) -> f64) -> Vec<Tick> {
    let mut t = ticks;
    while t.len() > 2
        && t.windows(2)
            .any(|w| (px(w[1].value) - px(w[0].value)).abs() < gap(&w[0], &w[1]))
    {
        t = t.into_iter().step_by(2).collect();
    }
    t
}

/// Draws panel `p` in the box at (x0, y0) of size (w, h), its plot area at least `margins`
/// (left, right) px in from the box's sides; returns the margins it took.
fn draw_panel(
    s: &mut Svg,
    p: &Panel,
    (x0, y0): (f64, f64),
    (w, h): (f64, f64),
    margins: (f64, f64),
) -> (f64, f64) {
    let all: Vec<(f64, f64)> = p.layers.iter().flat_map(|l| shown(p, &l.points)).collect();
    let fold = |f: fn(&(f64, f64)) -> f64| {
        all.iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            })
    };
    let lines_only = p.layers.iter().all(|l| matches!(l.mark, Mark::Line(_)));
    let (xl, xh) = fold(|q| q.0);
    let (yl, yh) = fold(|q| q.1);
    let (xl, xh) = range(xl, xh, p.x.log, if lines_only { 0.0 } else { 0.04 });
    let (yl, yh) = range(yl, yh, p.y.log, 0.06);
    let entries = legend_entries(p);
    let legend_w = entries
        .iter()
        .map(|(t, _)| text_width(t, LEGEND_PX))
        .fold(0.0, f64::max);
    let legend_w = if entries.is_empty() {
        0.0
    } else {
        legend_w + 48.0
    };
    let top = y0 + 8.0;
    let bottom = y0 + h - (TICK_PX + 8.0 + AXIS_TITLE_PX + 14.0);
    let y_ticks = thin(
        ticks(&p.y, yl, yh, ((bottom - top) / 55.0).max(2.0)),
        |v| to_px(v, yl, yh, p.y.log, bottom, top),
        |_, _| TICK_PX * 1.6,
    );
    let y_tick_w = y_ticks
        .iter()
        .map(|t| text_width(&t.label, TICK_PX))
        .fold(0.0, f64::max);
    let left = x0 + 12.0 + AXIS_TITLE_PX + 10.0 + y_tick_w + 8.0;
    let x_ticks_guess = ticks(&p.x, xl, xh, 7.0);
    let last_half = x_ticks_guess
        .last()
        .map_or(0.0, |t| text_width(&t.label, TICK_PX) / 2.0);
    let right = x0 + w - 12.0 - legend_w - if legend_w > 0.0 { 12.0 } else { last_half };
    let right = right.min(x0 + w - 12.0 - last_half).min(x0 + w - margins.1);
    let left = left.max(x0 + margins.0);
    let px = |v: f64| to_px(v, xl, xh, p.x.log, left, right);
    let py = |v: f64| to_px(v, yl, yh, p.y.log, bottom, top);
    // Grid, frame, ticks and axis titles.
    let grid = x_ticks_and_grid(s, &p.x, (xl, xh), (left, right), (top, bottom));
    for t in &y_ticks {
        s.polyline(
            &[(left, py(t.value)), (right, py(t.value))],
            &grid,
            "grid",
            None,
        );
        s.text(
            left - 6.0,
            py(t.value) + TICK_PX * 0.35,
            TICK_PX,
            Anchor::End,
            &t.label,
            "tick",
            BLACK,
            false,
        );
    }
    frame(s, (left, right), (top, bottom));
    s.text(
        (left + right) / 2.0,
        y0 + h - 12.0,
        AXIS_TITLE_PX,
        Anchor::Middle,
        &p.x.label.title(),
        "axis-title",
        BLACK,
        false,
    );
    s.text(
        x0 + 12.0 + AXIS_TITLE_PX * 0.8,
        (top + bottom) / 2.0,
        AXIS_TITLE_PX,
        Anchor::Middle,
        &p.y.label.title(),
        "axis-title",
        BLACK,
        true,
    );
    // The data, clipped to the plot area.
    let clip = s.clip(left, top, right - left, bottom - top);
    for l in &p.layers {
        let pts: Vec<(f64, f64)> = shown(p, &l.points)
            .into_iter()
            .map(|(x, y)| (px(x), py(y)))
            .collect();
        draw_marks(s, l, &pts, Some(&clip));
        if let (Some(t), Some(&(x, y))) = (&l.end_label, pts.last()) {
            s.text(
                x + 4.0,
                y - 4.0,
                12.0,
                Anchor::Start,
                t,
                "note",
                l.colour,
                false,
            );
        }
    }
    for n in &p.notes {
        if n.at.0.is_finite() && n.at.1.is_finite() {
            // Left of the point when the text would leave the plot area on the right.
            let (x, y) = (px(n.at.0), py(n.at.1) + n.offset.1);
            if x + n.offset.0 + text_width(&n.text, 14.0) > right {
                s.text(
                    x - n.offset.0,
                    y,
                    14.0,
                    Anchor::End,
                    &n.text,
                    "note",
                    BLACK,
                    false,
                );
            } else {
                s.text(
                    x + n.offset.0,
                    y,
                    14.0,
                    Anchor::Start,
                    &n.text,
                    "note",
                    BLACK,
                    false,
                );
            }
        }
    }
    // The legend, beside the plot area.
    if !entries.is_empty() {
        let fits = (((bottom - top) - 12.0) / LEGEND_ROW_PX).floor().max(1.0) as usize;
        let (shown_entries, more) = if entries.len() > fits {
            (&entries[..fits - 1], entries.len() - (fits - 1))
        } else {
            (&entries[..], 0)
        };
        let rows = shown_entries.len() + usize::from(more > 0);
        let lx = x0 + w - 12.0 - legend_w;
        legend_box(s, (lx, top), legend_w, rows);
        for (k, (t, l)) in shown_entries.iter().enumerate() {
            let cy = legend_row_y(top, k);
            legend_mark(s, l, (lx + 8.0, cy));
            legend_text(s, (lx, cy), t);
        }
        if more > 0 {
            legend_text(
                s,
                (lx, legend_row_y(top, rows - 1)),
                &format!("… {more} more"),
            );
        }
    }
    (left - x0, x0 + w - right)
}

/// The x axis' grid lines and tick labels under the plot area (left..right, top..bottom) of
/// `lo..hi`, thinned so labels keep 10 px apart; the grid's stroke.
fn x_ticks_and_grid(
    s: &mut Svg,
    axis: &Axis,
    (lo, hi): (f64, f64),
    (left, right): (f64, f64),
    (top, bottom): (f64, f64),
) -> Stroke {
    let px = |v: f64| to_px(v, lo, hi, axis.log, left, right);
    let x_ticks = thin(
        ticks(axis, lo, hi, ((right - left) / 100.0).max(2.0)),
        px,
        |a, b| (text_width(&a.label, TICK_PX) + text_width(&b.label, TICK_PX)) / 2.0 + 10.0,
    );
    let grid = Stroke {
        colour: GRID,
        width: 1.0,
        dash: None,
    };
    for t in &x_ticks {
        s.polyline(
            &[(px(t.value), top), (px(t.value), bottom)],
            &grid,
            "grid",
            None,
        );
        s.text(
            px(t.value),
            bottom + 6.0 + TICK_PX * 0.9,
            TICK_PX,
            Anchor::Middle,
            &t.label,
            "tick",
            BLACK,
            false,
        );
    }
    grid
}

/// The plot area's frame.
fn frame(s: &mut Svg, (left, right): (f64, f64), (top, bottom): (f64, f64)) {
    let frame = Stroke {
        colour: Colour(90, 90, 90),
        width: 1.0,
        dash: None,
    };
    s.rect(
        left,
        top,
        right - left,
        bottom - top,
        None,
        Some(&frame),
        "frame",
    );
}

fn stroke_of(l: &Layer, width: f64) -> Stroke {
    Stroke {
        colour: l.colour,
        width,
        dash: l.dash,
    }
}

fn draw_marks(s: &mut Svg, l: &Layer, pts: &[(f64, f64)], clip: Option<&str>) {
    match l.mark {
        Mark::Line(w) => s.polyline(pts, &stroke_of(l, w), "data", clip),
        Mark::Dots(r) => {
            for &q in pts {
                s.circle(q, r, Some(l.colour), None, "data", clip);
            }
        }
        Mark::DotsJoined(r) => {
            s.polyline(pts, &stroke_of(l, 1.2), "data", clip);
            for &q in pts {
                s.circle(q, r, Some(l.colour), None, "data", clip);
            }
        }
        Mark::Rings(r) => {
            for &q in pts {
                s.circle(q, r, None, Some(&stroke_of(l, 2.0)), "data", clip);
            }
        }
        Mark::Crosses(d) => {
            for &(x, y) in pts {
                let st = stroke_of(l, 2.0);
                s.polyline(&[(x - d, y - d), (x + d, y + d)], &st, "data", clip);
                s.polyline(&[(x - d, y + d), (x + d, y - d)], &st, "data", clip);
            }
        }
    }
}

/// Height of a legend's row, px.
const LEGEND_ROW_PX: f64 = LEGEND_PX * 1.6;

/// A legend's white box with a grey border, its top left corner at `at`, `rows` rows tall.
fn legend_box(s: &mut Svg, at: (f64, f64), width: f64, rows: usize) {
    let border = Stroke {
        colour: Colour(160, 160, 160),
        width: 1.0,
        dash: None,
    };
    s.rect(
        at.0,
        at.1,
        width,
        rows as f64 * LEGEND_ROW_PX + 12.0,
        Some(Colour(255, 255, 255)),
        Some(&border),
        "legend",
    );
}

/// The centre height of row `k` of a legend whose box starts at `top`.
fn legend_row_y(top: f64, k: usize) -> f64 {
    top + 6.0 + LEGEND_ROW_PX * (k as f64 + 0.5)
}

/// A legend entry's text beside its mark, in the row centred on `cy` of the box at `lx`.
fn legend_text(s: &mut Svg, (lx, cy): (f64, f64), text: &str) {
    s.text(
        lx + 38.0,
        cy + LEGEND_PX * 0.35,
        LEGEND_PX,
        Anchor::Start,
        text,
        "legend-text",
        BLACK,
        false,
    );
}

/// A layer's mark in the legend, 24 px wide from `x`, centred on `cy`.
fn legend_mark(s: &mut Svg, l: &Layer, (x, cy): (f64, f64)) {
    let mid = (x + 12.0, cy);
    match l.mark {
        Mark::Line(w) => s.polyline(
            &[(x, cy), (x + 24.0, cy)],
            &stroke_of(l, w),
            "legend-mark",
            None,
        ),
        Mark::Dots(r) => s.circle(mid, r.max(3.0), Some(l.colour), None, "legend-mark", None),
        Mark::DotsJoined(r) => {
            s.polyline(
                &[(x, cy), (x + 24.0, cy)],
                &stroke_of(l, 1.2),
                "legend-mark",
                None,
            );
            s.circle(mid, r, Some(l.colour), None, "legend-mark", None);
        }
        Mark::Rings(r) => s.circle(
            mid,
            r.min(7.0),
            None,
            Some(&stroke_of(l, 2.0)),
            "legend-mark",
            None,
        ),
        Mark::Crosses(d) => {
            let st = stroke_of(l, 2.0);
            s.polyline(
                &[(mid.0 - d, cy - d), (mid.0 + d, cy + d)],
                &st,
                "legend-mark",
                None,
            );
            s.polyline(
                &[(mid.0 - d, cy + d), (mid.0 + d, cy - d)],
                &st,
                "legend-mark",
                None,
            );
        }
    }
}

/// Height of one row of a bar chart (px).
const ROW_PX: f64 = 44.0;

/// One bar of a bar chart: its value and its interval (NaN ends: none drawn).
#[derive(Clone, Copy, Debug)]
pub struct Bar {
    pub value: f64,
    pub low: f64,
    pub high: f64,
}

/// One panel of a horizontal bar chart: a row per label (top first), and in each row one bar
/// per series (S1 and ST of a factor), each with its interval as a whisker.
pub struct BarPanel<'a> {
    pub title: &'a str,
    pub x: Axis,
    pub labels: &'a [String],
    /// Each series' name and its bar in every row.
    pub series: &'a [(&'a str, Vec<Bar>)],
}

/// Horizontal bar charts with interval whiskers, one panel per entry stacked: SVG.
pub fn bar_chart(title: &str, panels: &[BarPanel]) -> String {
    let sizes: Vec<f64> = panels
        .iter()
        .map(|p| 34.0 + 62.0 + p.labels.len().max(1) as f64 * ROW_PX)
        .collect();
    let header = 16.0 + TITLE_PX + 12.0;
    let width = 960.0;
    let mut s = Svg::new(width, header + sizes.iter().sum::<f64>());
    s.text(
        width / 2.0,
        16.0 + TITLE_PX * 0.8,
        TITLE_PX,
        Anchor::Middle,
        title,
        "title",
        BLACK,
        false,
    );
    let mut y0 = header;
    for (p, &h) in panels.iter().zip(&sizes) {
        draw_bar_panel(&mut s, p, y0, width);
        y0 += h;
    }
    s.finish()
}

fn draw_bar_panel(s: &mut Svg, p: &BarPanel, y0: f64, width: f64) {
    let n = p.labels.len().max(1);
    let ends = p.series.iter().flat_map(|(_, bars)| {
        bars.iter()
            .flat_map(|b| [b.value, b.low, b.high])
            .filter(|v| v.is_finite())
    });
    let (lo, hi) = ends.fold((0.0f64, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let (xl, xh) = range(lo, hi.max(lo + 1e-12), false, 0.05);
    s.text(
        width / 2.0,
        y0 + 18.0,
        16.0,
        Anchor::Middle,
        p.title,
        "panel-title",
        BLACK,
        false,
    );
    let label_w = p
        .labels
        .iter()
        .map(|l| text_width(l, TICK_PX))
        .fold(0.0, f64::max)
        .min(300.0);
    let names: Vec<String> = p.series.iter().map(|(n, _)| n.to_string()).collect();
    let legend_w = if p.series.len() > 1 {
        names
            .iter()
            .map(|t| text_width(t, LEGEND_PX))
            .fold(0.0, f64::max)
            + 48.0
    } else {
        0.0
    };
    let left = 16.0 + label_w + 10.0;
    let right = width - 16.0 - legend_w - if legend_w > 0.0 { 12.0 } else { 0.0 };
    let top = y0 + 34.0;
    let bottom = top + n as f64 * ROW_PX;
    let px = |v: f64| to_px(v, xl, xh, false, left, right);
    x_ticks_and_grid(s, &p.x, (xl, xh), (left, right), (top, bottom));
    frame(s, (left, right), (top, bottom));
    s.text(
        (left + right) / 2.0,
        bottom + 6.0 + TICK_PX + 8.0 + AXIS_TITLE_PX,
        AXIS_TITLE_PX,
        Anchor::Middle,
        &p.x.label.title(),
        "axis-title",
        BLACK,
        false,
    );
    let m = p.series.len().max(1) as f64;
    let bar_h = 0.8 * ROW_PX / m;
    let whisker = Stroke {
        colour: BLACK,
        width: 1.2,
        dash: None,
    };
    for (k, (_, bars)) in p.series.iter().enumerate() {
        let colour = style(k).0;
        for (r, b) in bars.iter().enumerate().take(n) {
            let y = top + r as f64 * ROW_PX + 0.1 * ROW_PX + k as f64 * bar_h;
            if b.value.is_finite() {
                let (a, z) = (px(0.0f64.min(b.value)), px(0.0f64.max(b.value)));
                s.rect(a, y, z - a, bar_h, Some(colour), None, "data");
            }
            if b.low.is_finite() && b.high.is_finite() {
                let (a, z, c) = (px(b.low), px(b.high), y + bar_h / 2.0);
                s.polyline(&[(a, c), (z, c)], &whisker, "data", None);
                s.polyline(
                    &[(a, c - bar_h / 4.0), (a, c + bar_h / 4.0)],
                    &whisker,
                    "data",
                    None,
                );
                s.polyline(
                    &[(z, c - bar_h / 4.0), (z, c + bar_h / 4.0)],
                    &whisker,
                    "data",
                    None,
                );
            }
        }
    }
    for (r, label) in p.labels.iter().enumerate() {
        let cy = top + (r as f64 + 0.5) * ROW_PX;
        s.text(
            left - 8.0,
            cy + TICK_PX * 0.35,
            TICK_PX,
            Anchor::End,
            label,
            "tick",
            BLACK,
            false,
        );
    }
    if legend_w > 0.0 {
        let lx = width - 16.0 - legend_w;
        legend_box(s, (lx, top), legend_w, names.len());
        for (k, name) in names.iter().enumerate() {
            let cy = legend_row_y(top, k);
            s.rect(
                lx + 8.0,
                cy - 5.0,
                24.0,
                10.0,
                Some(style(k).0),
                None,
                "legend-mark",
            );
            legend_text(s, (lx, cy), name);
        }
    }
}
