//! Small helpers shared by the pictures (`sg optimize --svg`, `sg sweep --svg`, `sg plot`).

use plotters::coord::CoordTranslate;
use plotters::prelude::*;

/// `[min, max]` of `values` with a 5 % margin on each side (a unit interval around a single
/// value, `[-1, 1]` for no values).
pub fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 };
    (lo - pad, hi + pad)
}

/// The boxed legend of a chart's labelled series (white, half-transparent, black border), in
/// `corner`, with labels of `font_size` px.
///
/// # Errors
/// What the drawing backend reports.
pub fn draw_legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    corner: SeriesLabelPosition,
    font_size: u32,
) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(corner)
        .label_font(("sans-serif", font_size))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pads_and_never_collapses() {
        assert_eq!(padded_range([0.0, 1.0].into_iter()), (-0.05, 1.05));
        assert_eq!(padded_range([2.0].into_iter()), (1.5, 2.5));
        assert_eq!(padded_range(std::iter::empty()), (-1.0, 1.0));
    }
}
