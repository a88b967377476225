//! The sweep figures: sizes, text, data where it belongs in the picture,
//! bad input refused.

use formctl_viz::plot::PlotError;
use formctl_viz::sweep::{
    HEATMAP_SIZE, HISTOGRAM_SIZE, HeatmapFigure, HistogramFigure, Mark, SERIES_SIZE, SeriesFigure,
    nice, render_heatmaps, render_histograms, render_series,
};

const BLUE: [u8; 3] = [31, 119, 180];

fn series(success: f64, marks: &[Mark]) -> formctl_viz::plot::Figure {
    let labels: Vec<String> = ["0.05", "0.1", "0.2"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let x = [0.05, 0.1, 0.2];
    let s = Some((success, (success - 0.1).max(0.0), (success + 0.1).min(1.0)));
    render_series(&SeriesFigure {
        title: "test",
        key: "simulation.period",
        labels: &labels,
        x: Some(&x),
        log_x: true,
        success: &[s, s, s],
        diverged: &[Some(0.0), Some(0.0), Some(0.5)],
        time: &[[Some(10.0), Some(20.0), Some(30.0)]; 3],
        marks,
    })
    .unwrap()
}

/// Mean row of the pixels of exactly `colour` in the upper half.
fn mean_row(rgb: &[u8], (w, h): (u32, u32), colour: [u8; 3]) -> f64 {
    let (mut sum, mut n) = (0.0, 0.0);
    for y in 0..h / 2 {
        for x in 0..w {
            let k = 3 * (y * w + x) as usize;
            if rgb[k..k + 3] == colour {
                sum += y as f64;
                n += 1.0;
            }
        }
    }
    assert!(n > 50.0, "only {n} pixels of the converged line");
    sum / n
}

#[test]
fn the_converged_share_is_drawn_at_its_height() {
    let marks = [Mark {
        label: "Theorem 2's h_max = 0.0379".into(),
        x: 0.0379,
    }];
    let all = series(1.0, &marks);
    let none = series(0.0, &marks);
    assert_eq!((all.width, all.height), SERIES_SIZE);
    assert!(
        all.svg.contains("Theorem 2&apos;s h_max = 0.0379")
            || all.svg.contains("Theorem 2's h_max = 0.0379")
    );
    assert!(all.svg.contains("simulation.period"));
    let (hi, lo) = (
        mean_row(&all.to_rgb().unwrap(), SERIES_SIZE, BLUE),
        mean_row(&none.to_rgb().unwrap(), SERIES_SIZE, BLUE),
    );
    // 100% is near the top of the upper panel, 0% near its bottom; the
    // panel is about 380 px high.
    assert!(lo - hi > 200.0, "100% at row {hi}, 0% at row {lo}");
    let png = all.to_png().unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn heatmaps_and_histograms_draw_and_refuse_ragged_data() {
    let xl: Vec<String> = vec!["a".into(), "b".into()];
    let yl: Vec<String> = vec!["1".into()];
    let f = render_heatmaps(&HeatmapFigure {
        title: "t",
        y_key: "controller.c",
        y_labels: &yl,
        x_key: "topology.preset",
        x_labels: &xl,
        success: &[vec![Some(0.25), None]],
        median_time: &[vec![Some(3.0), None]],
    })
    .unwrap();
    assert_eq!((f.width, f.height), HEATMAP_SIZE);
    assert!(f.svg.contains("25%") && f.svg.contains("topology.preset"));
    let e = render_heatmaps(&HeatmapFigure {
        title: "t",
        y_key: "k",
        y_labels: &yl,
        x_key: "j",
        x_labels: &xl,
        success: &[vec![Some(0.25)]],
        median_time: &[vec![Some(3.0), None]],
    })
    .unwrap_err();
    assert!(matches!(e, PlotError::InvalidInput { .. }), "{e}");
    // Nothing converged: the histogram still draws.
    let h = render_histograms(&HistogramFigure {
        title: "t",
        convergence_time: &[],
        closest_approach: &[0.1, 0.2, 0.2, 0.5],
        closest_marks: &[Mark {
            label: "10% of R_min".into(),
            x: 0.06,
        }],
    })
    .unwrap();
    assert_eq!((h.width, h.height), HISTOGRAM_SIZE);
    assert!(h.svg.contains("0 run(s) that converged"));
}

#[test]
fn series_refuses_mismatched_lengths() {
    let labels: Vec<String> = vec!["1".into(), "2".into()];
    let e = render_series(&SeriesFigure {
        title: "t",
        key: "k",
        labels: &labels,
        x: Some(&[1.0, 2.0]),
        log_x: false,
        success: &[None],
        diverged: &[None, None],
        time: &[[None; 3]; 2],
        marks: &[],
    })
    .unwrap_err();
    assert!(
        e.to_string().contains("success has 1 entries for 2 values"),
        "{e}"
    );
}

#[test]
fn axis_numbers_are_short() {
    assert_eq!(nice(0.1), "0.1");
    assert_eq!(nice(39.300000000000004), "39.3");
    assert_eq!(nice(0.0379), "0.0379");
    assert_eq!(nice(0.0), "0");
    assert_eq!(nice(1.5e-5), "1.50e-5");
    assert_eq!(nice(-2.0), "-2");
}
