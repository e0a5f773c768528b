//! Line plots for people to look at (learning curves), drawn with plotters.

use anyhow::{Context, Result, anyhow};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::path::Path;

/// Draws with `draw` on a `size` (width, height) canvas in memory, then writes it to
/// `path` as a PNG through a temporary file beside it: a failed write names the
/// file and its I/O error and leaves no half-written image, and an existing image
/// is replaced whole.
pub fn png(
    path: &Path,
    size: (u32, u32),
    draw: impl for<'a> FnOnce(DrawingArea<BitMapBackend<'a>, Shift>) -> Result<()>,
) -> Result<()> {
    let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
    draw(BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area())?;
    let name = path
        .file_name()
        .ok_or_else(|| anyhow!("{}: not a file name", path.display()))?;
    let tmp = path.with_file_name(format!(".{}.tmp", name.to_string_lossy()));
    let written = (|| -> Result<()> {
        let file = std::fs::File::create(&tmp)?;
        let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), size.0, size.1);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        // The `image` crate's defaults, which plotters used: without the adaptive
        // filter the plots come out twice as large.
        encoder.set_compression(png::Compression::Default);
        encoder.set_filter(png::FilterType::Sub);
        encoder.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(&rgb)?;
        writer.finish()?;
        std::fs::rename(&tmp, path)?;
        Ok(())
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written.with_context(|| format!("writing {}", path.display()))
}

/// One named series of (x, y) points.
pub struct Series<'a> {
    /// Legend label.
    pub label: &'a str,
    /// `(x, y)` points of the line, in drawing order.
    pub points: Vec<(f64, f64)>,
}

/// Draws `series` as lines with markers into a PNG at `path`.
pub fn lines(
    path: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[Series],
) -> Result<()> {
    crate::fonts::register()?;
    let e = |err: DrawingAreaErrorKind<_>| anyhow!("drawing {}: {err:?}", path.display());
    let all: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .collect();
    if all.is_empty() {
        return Err(anyhow!("nothing to plot in {}", path.display()));
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in &all {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let pad = ((y1 - y0) * 0.05).max(1e-6);
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    crate::plot::png(path, (800, 480), |root| {
        root.fill(&WHITE).map_err(e)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(14)
            .x_label_area_size(42)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .x_label_formatter(&|x| compact(*x))
            .y_label_formatter(&|y| compact(*y))
            .draw()
            .map_err(e)?;
        let colors = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];
        for (i, s) in series.iter().enumerate() {
            let c = colors[i % colors.len()];
            chart
                .draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(2)))
                .map_err(e)?
                .label(s.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::LowerRight)
            .draw()
            .map_err(e)?;
        root.present().map_err(e)?;
        Ok(())
    })
}

/// `1500000` → `1.5M`, `2500` → `2.5k`, `12.5` → `12.5`.
fn compact(v: f64) -> String {
    let a = v.abs();
    let s = if a >= 1e6 {
        format!("{:.1}M", v / 1e6)
    } else if a >= 1e4 {
        format!("{:.0}k", v / 1e3)
    } else if a >= 100.0 || v == v.trunc() {
        format!("{v:.0}")
    } else {
        format!("{v:.2}")
    };
    s.replace(".0M", "M")
}

/// Draws `values[row][col]` (each in [0, 1]) as a heat map into a PNG at `path`:
/// columns left to right, rows bottom to top, dark blue 0 to yellow 1.
pub fn heat_map(
    path: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    values: &[Vec<f64>],
) -> Result<()> {
    crate::fonts::register()?;
    let e = |err: DrawingAreaErrorKind<_>| anyhow!("drawing {}: {err:?}", path.display());
    let rows = values.len();
    let cols = values.first().map_or(0, Vec::len);
    if rows == 0 || cols == 0 || values.iter().any(|r| r.len() != cols) {
        return Err(anyhow!(
            "{}: a heat map needs a full, non-empty grid",
            path.display()
        ));
    }
    crate::plot::png(path, (900, 760), |root| {
        root.fill(&WHITE).map_err(e)?;
        let (main, bar) = root.split_horizontally(820);
        let mut chart = ChartBuilder::on(&main)
            .caption(title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.5f64..cols as f64 + 0.5, 0.5f64..rows as f64 + 0.5)
            .map_err(e)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .draw()
            .map_err(e)?;
        let color = viridis;
        chart
            .draw_series(values.iter().enumerate().flat_map(|(r, row)| {
                row.iter().enumerate().map(move |(c, &v)| {
                    let (x, y) = (c as f64 + 1.0, r as f64 + 1.0);
                    Rectangle::new([(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)], color(v).filled())
                })
            }))
            .map_err(e)?;
        // Colour bar.
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(40)
            .margin_bottom(50)
            .y_label_area_size(30)
            .build_cartesian_2d(0f64..1f64, 0f64..1f64)
            .map_err(e)?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(5)
            .draw()
            .map_err(e)?;
        cb.draw_series((0..100).map(|i| {
            let v = i as f64 / 100.0;
            Rectangle::new([(0.0, v), (1.0, v + 0.01)], color(v).filled())
        }))
        .map_err(e)?;
        root.present().map_err(e)?;
        Ok(())
    })
}

/// A five-stop approximation of the viridis colour map (perceptually ordered,
/// readable in grey and by colour-blind readers).
fn viridis(v: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = v.clamp(0.0, 1.0) * 4.0;
    let i = (t.floor() as usize).min(3);
    let f = t - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |x: f64, y: f64| (x + (y - x) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The head of a grid figure: its title, then a legend whose entries go as many a line
/// as fit at 150 px each.
struct GridHead {
    per_line: usize,
    /// Pixels from one entry to the next on a line.
    step: i32,
    /// The head's height in pixels.
    height: u32,
}

impl GridHead {
    /// The head of a figure `width` pixels wide with a legend entry per name in `names`:
    /// at least 150 px each, wider where the longest name needs it.
    fn new(width: u32, names: &[&str]) -> Self {
        let entries = names.len();
        let widest = names.iter().map(|n| entry_width(n)).max().unwrap_or(0);
        let per_line = ((width as usize).saturating_sub(24) / widest.max(150) as usize)
            .clamp(1, entries.max(1));
        GridHead {
            per_line,
            step: width.saturating_sub(24) as i32 / per_line as i32,
            height: 44 + 24 * entries.div_ceil(per_line) as u32,
        }
    }

    /// The top left corner of legend entry `i`.
    fn at(&self, i: usize) -> (i32, i32) {
        (
            12 + self.step * (i % self.per_line) as i32,
            44 + 24 * (i / self.per_line) as i32,
        )
    }

    /// Draws the title, and `labels` as entries `0..labels.len()`: a square of each
    /// one's colour (`colors`) and its name.
    fn draw<DB: DrawingBackend>(
        &self,
        head: &DrawingArea<DB, Shift>,
        title: &str,
        labels: &[(&str, usize)],
        colors: &[RGBColor],
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        head.draw(&Text::new(title, (12, 8), ("sans-serif", 22)))?;
        for (i, ((l, _), c)) in labels.iter().zip(colors).enumerate() {
            let (x, y) = self.at(i);
            head.draw(&Rectangle::new([(x, y), (x + 16, y + 16)], c.filled()))?;
            head.draw(&Text::new(*l, (x + 20, y), ("sans-serif", 15)))?;
        }
        Ok(())
    }
}

/// Pixels a legend entry takes: its mark (a square, or a line of 24 px), the gap to its
/// name, the name in 15 px sans-serif and a gap to the next entry.
fn entry_width(name: &str) -> u32 {
    // Measured in the bundled font; if it cannot be, 9 px a character, above DejaVu
    // Sans's average width at this size (about 8 px).
    let text = crate::fonts::register()
        .ok()
        .and_then(|()| ("sans-serif", 15).into_font().box_size(name).ok())
        .map_or(9 * name.chars().count() as u32, |(w, _)| w);
    30 + text + 20
}

/// One panel of a bar grid: a title and one `(value, error)` per bar (None: no bar).
pub struct BarPanel {
    /// Panel title.
    pub title: String,
    /// Bar heights and their error half-widths, in the order of the legend labels.
    pub bars: Vec<Option<(f64, f64)>>,
    /// Bars to mark with a star above them.
    pub starred: Vec<usize>,
    /// A reference value per bar (the paper's), drawn as a black tick across it; empty
    /// or None: no tick.
    pub marks: Vec<Option<f64>>,
}

/// Draws `panels` as a grid of bar charts (`cols` panels per row, left to right,
/// then top to bottom) into a PNG at `path`, with one colour per bar label
/// (`labels`: each label and its [`palette`] slot) and a legend across the top; the
/// y axis runs from `y_range.0` to `y_range.1`.
pub fn bar_grid(
    path: &Path,
    title: &str,
    labels: &[(&str, usize)],
    panels: &[BarPanel],
    cols: usize,
    y_range: (f64, f64),
) -> Result<()> {
    crate::fonts::register()?;
    let e = |err: DrawingAreaErrorKind<_>| anyhow!("drawing {}: {err:?}", path.display());
    if panels.is_empty() || labels.is_empty() || cols == 0 {
        return Err(anyhow!(
            "{}: a bar grid needs panels and labels",
            path.display()
        ));
    }
    for p in panels {
        // Ticks are optional: none, or one per bar.
        let ticks = (!p.marks.is_empty()).then_some(("ticks", p.marks.len()));
        for (what, n) in std::iter::once(("bars", p.bars.len())).chain(ticks) {
            if n != labels.len() {
                return Err(anyhow!(
                    "{}: panel {:?} has {n} {what} for {} labels",
                    path.display(),
                    p.title,
                    labels.len()
                ));
            }
        }
    }
    let rows = panels.len().div_ceil(cols);
    let w = 330 * cols as u32;
    let names: Vec<&str> = labels.iter().map(|&(l, _)| l).collect();
    let legend = GridHead::new(w, &names);
    let h = 250 * rows as u32 + legend.height;
    let colors: Vec<RGBColor> = labels.iter().map(|&(_, slot)| palette(slot)).collect();
    crate::plot::png(path, (w, h), |root| {
        root.fill(&WHITE).map_err(e)?;
        let (head, body) = root.split_vertically(legend.height);
        legend.draw(&head, title, labels, &colors).map_err(e)?;
        let n = labels.len() as f64;
        for (area, p) in body.split_evenly((rows, cols)).iter().zip(panels) {
            let mut chart = ChartBuilder::on(area)
                .caption(&p.title, ("sans-serif", 16))
                .margin(8)
                .y_label_area_size(34)
                .x_label_area_size(6)
                .build_cartesian_2d(0f64..n, y_range.0..y_range.1)
                .map_err(e)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .disable_x_axis()
                .y_labels(5)
                .draw()
                .map_err(e)?;
            if p.bars.iter().all(Option::is_none) {
                let mid = (y_range.0 + y_range.1) / 2.0;
                chart
                    .draw_series(std::iter::once(Text::new(
                        "no runs yet",
                        (n * 0.3, mid),
                        ("sans-serif", 16)
                            .into_font()
                            .color(&RGBColor(128, 128, 128)),
                    )))
                    .map_err(e)?;
            }
            // A method at 0 (the worst) still gets a sliver, so that it reads apart from
            // a method with no runs.
            let sliver = (y_range.1 - y_range.0) * 0.012;
            for (i, bar) in p.bars.iter().enumerate() {
                let Some((v, err)) = *bar else { continue };
                let (x0, x1) = (i as f64 + 0.12, i as f64 + 0.88);
                let top = v.max(sliver).clamp(y_range.0, y_range.1);
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x0, y_range.0.max(0.0).min(top)), (x1, top)],
                        colors[i].filled(),
                    )))
                    .map_err(e)?;
                if err > 0.0 {
                    let xm = i as f64 + 0.5;
                    let (lo, hi) = (
                        (v - err).clamp(y_range.0, y_range.1),
                        (v + err).clamp(y_range.0, y_range.1),
                    );
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![(xm, lo), (xm, hi)],
                            BLACK.stroke_width(1),
                        )))
                        .map_err(e)?;
                }
                if p.starred.contains(&i) {
                    // Text hangs down from its anchor: anchor it above the bar (and its
                    // error bar), but never above the plot.
                    let span = y_range.1 - y_range.0;
                    let y = ((v + err).max(v) + span * 0.13).min(y_range.1 - span * 0.01);
                    chart
                        .draw_series(std::iter::once(Text::new(
                            "*",
                            (i as f64 + 0.32, y),
                            ("sans-serif", 24),
                        )))
                        .map_err(e)?;
                }
            }
            // The ticks last, over the bars; also where a bar has no runs yet.
            for (i, m) in p.marks.iter().enumerate() {
                let Some(m) = *m else { continue };
                if (y_range.0..=y_range.1).contains(&m) {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![(i as f64 + 0.04, m), (i as f64 + 0.96, m)],
                            BLACK.stroke_width(3),
                        )))
                        .map_err(e)?;
                }
            }
        }
        root.present().map_err(e)?;
        Ok(())
    })
}

/// One line of a [`curve_grid`] panel.
pub struct Curve {
    /// Its label's index in the grid's `labels` (which sets its colour).
    pub label: usize,
    /// `(x, y)` points, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// Drawn dashed (the grid's `styles.1`) rather than solid (`styles.0`).
    pub dashed: bool,
}

/// One panel of a [`curve_grid`]: a title and its lines (its own y range).
pub struct CurvePanel {
    /// Panel title.
    pub title: String,
    /// The lines.
    pub curves: Vec<Curve>,
}

/// Draws `panels` as a grid of line charts (`cols` per row) into a PNG at `path`,
/// one colour per label (`labels`: each label and its [`palette`] slot), with a legend
/// across the top that also says what a solid and a dashed line are (`styles`); at
/// least 900 px wide. Every panel's x axis starts at 0 and is labelled `x_desc`; its
/// y range fits its lines.
pub fn curve_grid(
    path: &Path,
    title: &str,
    labels: &[(&str, usize)],
    styles: (&str, &str),
    x_desc: &str,
    panels: &[CurvePanel],
    cols: usize,
) -> Result<()> {
    crate::fonts::register()?;
    let e = |err: DrawingAreaErrorKind<_>| anyhow!("drawing {}: {err:?}", path.display());
    if panels.is_empty() || labels.is_empty() || cols == 0 {
        return Err(anyhow!(
            "{}: a curve grid needs panels and labels",
            path.display()
        ));
    }
    for p in panels {
        if let Some(c) = p.curves.iter().find(|c| c.label >= labels.len()) {
            return Err(anyhow!(
                "{}: panel {:?} has a line of label {} for {} labels",
                path.display(),
                p.title,
                c.label,
                labels.len()
            ));
        }
        // plotters loops forever over an axis with an infinite end.
        let finite = |q: &(f64, f64)| q.0.is_finite() && q.1.is_finite();
        if let Some(q) = p.curves.iter().flat_map(|c| &c.points).find(|q| !finite(q)) {
            return Err(anyhow!(
                "{}: panel {:?} has a point that is not finite: {q:?}",
                path.display(),
                p.title
            ));
        }
    }
    let rows = panels.len().div_ceil(cols);
    // Wide enough for a title of about 80 characters however few the panels.
    let w = (560 * cols as u32).max(900);
    // The labels, then the two line styles.
    let names: Vec<&str> = labels
        .iter()
        .map(|&(l, _)| l)
        .chain([styles.0, styles.1])
        .collect();
    let legend = GridHead::new(w, &names);
    let h = 330 * rows as u32 + legend.height;
    let colors: Vec<RGBColor> = labels.iter().map(|&(_, slot)| palette(slot)).collect();
    crate::plot::png(path, (w, h), |root| {
        root.fill(&WHITE).map_err(e)?;
        let (head, body) = root.split_vertically(legend.height);
        legend.draw(&head, title, labels, &colors).map_err(e)?;
        for (k, (name, dashed)) in [(styles.0, false), (styles.1, true)]
            .into_iter()
            .enumerate()
        {
            let (x, y) = legend.at(labels.len() + k);
            let line = [(x, y + 8), (x + 24, y + 8)];
            if dashed {
                head.draw(&DashedPathElement::new(line, 5, 3, BLACK.stroke_width(2)))
                    .map_err(e)?;
            } else {
                head.draw(&PathElement::new(line, BLACK.stroke_width(2)))
                    .map_err(e)?;
            }
            head.draw(&Text::new(name, (x + 30, y), ("sans-serif", 15)))
                .map_err(e)?;
        }
        for (area, p) in body.split_evenly((rows, cols)).iter().zip(panels) {
            let pts = || p.curves.iter().flat_map(|c| c.points.iter().copied());
            let x1 = pts().map(|q| q.0).fold(1.0, f64::max);
            let (y0, y1) = pts().fold((f64::MAX, f64::MIN), |(a, b), q| (a.min(q.1), b.max(q.1)));
            let (y0, y1) = if y0 <= y1 { (y0, y1) } else { (0.0, 1.0) };
            // A flat panel still gets an axis its labels can tell apart.
            let span = y1 - y0;
            let pad = if span > 0.0 {
                span * 0.05
            } else {
                (y0.abs() * 0.05).max(1.0)
            };
            let mut chart = ChartBuilder::on(area)
                .caption(&p.title, ("sans-serif", 16))
                .margin(8)
                .x_label_area_size(36)
                .y_label_area_size(52)
                .build_cartesian_2d(0f64..x1, (y0 - pad)..(y1 + pad))
                .map_err(e)?;
            chart
                .configure_mesh()
                .x_desc(x_desc)
                .x_labels(6)
                .y_labels(6)
                .x_label_formatter(&|x| compact(*x))
                .y_label_formatter(&|y| compact(*y))
                .draw()
                .map_err(e)?;
            for c in &p.curves {
                let style = colors[c.label].stroke_width(2);
                if let [q] = c.points[..] {
                    // A line of one point draws nothing: a dot instead.
                    chart
                        .draw_series(std::iter::once(Circle::new(q, 3, style.filled())))
                        .map_err(e)?;
                } else if c.dashed {
                    chart
                        .draw_series(DashedLineSeries::new(c.points.iter().copied(), 6, 4, style))
                        .map_err(e)?;
                } else {
                    chart
                        .draw_series(LineSeries::new(c.points.iter().copied(), style))
                        .map_err(e)?;
                }
            }
        }
        root.present().map_err(e)?;
        Ok(())
    })
}

/// Colour `slot` of a fixed qualitative palette (Tableau 10; slots wrap around).
pub fn palette(slot: usize) -> RGBColor {
    const PALETTE: [(u8, u8, u8); 10] = [
        (78, 121, 167),
        (242, 142, 43),
        (225, 87, 89),
        (118, 183, 178),
        (89, 161, 79),
        (237, 201, 72),
        (176, 122, 161),
        (255, 157, 167),
        (156, 117, 95),
        (186, 176, 172),
    ];
    let c = PALETTE[slot % PALETTE.len()];
    RGBColor(c.0, c.1, c.2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_legend_wraps_its_entries_at_150_px() {
        // 660 px: 4 entries a line, 159 px apart; 9 entries take 3 lines.
        let h = GridHead::new(660, &["darl"; 9]);
        assert_eq!((h.per_line, h.step, h.height), (4, 159, 44 + 24 * 3));
        assert_eq!(h.at(0), (12, 44));
        assert_eq!(h.at(5), (12 + 159, 44 + 24));
        // Fewer entries than fit: spread over the width, one line.
        let h = GridHead::new(1120, &["darl", "gail"]);
        assert_eq!((h.per_line, h.step, h.height), (2, 548, 68));
    }

    #[test]
    fn a_legend_of_long_names_spaces_them_by_the_longest() {
        // `darl ppo-health`'s nine runs and two line styles on its 1,680 px: at 150 px
        // all eleven would fit a line, and the names ran into each other.
        let long = "window median / mean";
        let w = entry_width(long);
        assert!(w > 150 && w < 300, "{long:?}: {w} px");
        assert!(entry_width("humanoid airl-so s0") > entry_width("gail"));
        let names = [long; 11];
        let h = GridHead::new(1680, &names);
        assert!(
            h.step >= w as i32,
            "step {} for entries {w} px wide",
            h.step
        );
        assert_eq!(h.per_line, 1656 / w as usize);
        assert_eq!(h.height, 44 + 24 * 11u32.div_ceil(h.per_line as u32));
    }

    #[test]
    fn a_curve_grid_refuses_what_it_cannot_draw_and_draws_the_rest() {
        let dir = std::env::temp_dir().join(format!("darl-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("grid.png");
        let panel = |label| CurvePanel {
            title: "hopper · gravity".into(),
            curves: vec![Curve {
                label,
                points: vec![(0.0, 1.0), (1.0, 2.0)],
                dashed: false,
            }],
        };
        let draw = |panels: &[CurvePanel]| {
            curve_grid(&path, "t", &[("darl", 0)], ("a", "b"), "x", panels, 2)
        };
        let err = draw(&[panel(1)]).expect_err("label 1 of 1");
        assert!(
            err.to_string()
                .contains("\"hopper · gravity\" has a line of label 1 for 1 labels"),
            "{err}"
        );
        let mut inf = panel(0);
        inf.curves[0].points.push((2.0, f64::INFINITY));
        let err = draw(&[inf]).expect_err("an infinite y");
        assert!(err.to_string().contains("not finite"), "{err}");
        let err = draw(&[]).expect_err("no panels");
        assert!(err.to_string().contains("needs panels and labels"), "{err}");
        assert!(!path.exists(), "nothing written");
        // One point and a flat line draw (a dot; an axis around the value).
        let mut flat = panel(0);
        flat.curves.push(Curve {
            label: 0,
            points: vec![(0.5, 1.0)],
            dashed: true,
        });
        flat.curves[0].points[1].1 = 1.0;
        draw(&[flat]).expect("a flat panel with a one-point line");
        assert!(std::fs::read(&path).expect("png").starts_with(b"\x89PNG"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
