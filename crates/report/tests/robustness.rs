//! Arbitrary data (including NaN, ±∞, zeros, negatives, huge and tiny magnitudes) never
//! makes rendering panic: it either draws or reports a typed error.

use alignlab_report::{
    BarChart, BestCell, Envelope, EnvelopeStyle, Figure, HeatMap, LineChart, Panel, ReportError,
    Scale, ScatterPlot, Series, render_rgb, render_svg_string,
};
use proptest::prelude::*;

fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -1e3..1e3f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => (-300i32..300).prop_map(|e| 10f64.powi(e)),
        1 => (-300i32..300).prop_map(|e| -(10f64.powi(e))),
    ]
}

fn scale() -> impl Strategy<Value = Scale> {
    prop_oneof![Just(Scale::Linear), Just(Scale::Log)]
}

fn check(fig: &Figure) {
    for result in [
        render_svg_string(fig).map(|_| ()),
        render_rgb(fig).map(|_| ()),
    ] {
        match result {
            Ok(()) | Err(ReportError::Empty { .. }) | Err(ReportError::InvalidFigure { .. }) => {}
            Err(e) => panic!("unexpected error: {e}"),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn line_charts_never_panic(
        pts in prop::collection::vec((value(), value()), 0..30),
        env in prop::collection::vec((value(), value()), 0..30),
        refy in value(),
        y_scale in scale(),
        dashed in any::<bool>(),
    ) {
        let style = if dashed { EnvelopeStyle::Dashed } else { EnvelopeStyle::Band };
        let mut p = Panel::new("x", "y (u)")
            .with_series(Series::new("s", pts).with_envelope(Envelope::symmetric("±3σ", &env, style)).with_markers())
            .with_reference_line(refy, Some("ref"));
        p.y_scale = y_scale;
        check(&Figure::line("prop line", LineChart::single(p)).with_size(240, 160));
    }

    #[test]
    fn bars_heat_maps_and_scatter_never_panic(
        vals in prop::collection::vec(value(), 6),
        pts in prop::collection::vec((value(), value()), 0..30),
        s1 in scale(),
        s2 in scale(),
    ) {
        let cats: Vec<String> = (0..3).map(|i| format!("c{i}")).collect();
        let mut bars = BarChart::new(cats, "", "v").with_group("a", vals[..3].to_vec()).with_group("b", vals[3..].to_vec());
        bars.y_scale = s1;
        check(&Figure::bar("prop bars", bars).with_size(240, 160));

        let heat = HeatMap {
            x_label: "x".into(),
            y_label: "y".into(),
            value_label: "v".into(),
            x: vec![0.0, 1.0, 2.0],
            y: vec![-1.0, 1.0],
            values: vec![vals[..3].to_vec(), vals[3..].to_vec()],
            color_scale: s2,
            value_range: None,
            best: BestCell::Min,
            marks: Vec::new(),
        };
        check(&Figure::heat_map("prop heat", heat).with_size(240, 160));

        let mut sc = ScatterPlot::new("x", "y").with_set("s", pts.clone()).with_pareto("front", pts);
        sc.x_scale = s1;
        sc.y_scale = s2;
        check(&Figure::scatter("prop scatter", sc).with_size(240, 160));
    }
}

#[test]
fn figures_round_trip_through_json() {
    let fig = Figure::line(
        "json",
        LineChart::single(
            Panel::new("t (s)", "φ (″)")
                .with_series(Series::new("a", vec![(0.0, 1.0), (1.0, 2.5)])),
        ),
    );
    let text = serde_json::to_string(&fig).unwrap();
    let back: Figure = serde_json::from_str(&text).unwrap();
    assert_eq!(back, fig);
}
