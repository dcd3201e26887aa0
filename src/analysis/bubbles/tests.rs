//! Bubble detection against hand-built fields: threshold, voids, minimum size, interior εp, freeboard.

use super::*;

const EMULSION: f64 = 0.6;

/// An nx × ny grid of 0.5 m × 0.25 m cells (exact in f32), all emulsion.
fn bed(nx: usize, ny: usize) -> (Grid, Vec<f64>) {
    let grid = Grid {
        nx,
        ny,
        dx: 0.5,
        dy: 0.25,
        lz: 1.0,
    };
    (grid, vec![EMULSION; nx * ny])
}

/// Set the cells of columns i0..i1 and rows j0..j1 to `value`.
fn fill(
    field: &mut [f64],
    grid: &Grid,
    i: std::ops::Range<usize>,
    j: std::ops::Range<usize>,
    value: f64,
) {
    for jj in j {
        for ii in i.clone() {
            field[grid.cell(ii, jj)] = value;
        }
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

#[test]
fn threshold_is_the_mean_of_the_extremes() {
    assert_eq!(
        mean_of_extremes_threshold(&[0.1f64, 0.6, 0.3]).unwrap(),
        0.35
    );
    assert_eq!(mean_of_extremes_threshold(&[0.5f32]).unwrap(), 0.5);
    assert!(mean_of_extremes_threshold::<f64>(&[]).is_err());
    let e = mean_of_extremes_threshold(&[0.1, f64::NAN])
        .unwrap_err()
        .to_string();
    assert!(e.contains("cell 1"), "{e}");
    assert_eq!(emulsion_indicator(&[0.1, 0.35, 0.6], 0.35), vec![0, 1, 1]);
}

#[test]
fn two_square_voids() {
    // 10 × 8 cells; a 2 × 2 void at i 1..3, j 1..3 (εp 0.1) and a 3 × 3 one at i 5..8,
    // j 3..6 (εp 0.0 and one cell 0.09 to check the mean).
    let (grid, mut eps) = bed(10, 8);
    fill(&mut eps, &grid, 1..3, 1..3, 0.1);
    fill(&mut eps, &grid, 5..8, 3..6, 0.0);
    eps[grid.cell(6, 4)] = 0.09;
    let s = detect_bubbles(&eps, &grid, &BubbleOptions::default()).unwrap();
    assert_eq!(s.threshold, 0.3);
    assert_eq!(s.count, 2);
    assert!(s.excluded.is_empty());
    let (a, b) = (&s.bubbles[0], &s.bubbles[1]);
    let cell_area = 0.5 * 0.25;
    assert_eq!((a.cells, b.cells), (4, 9));
    assert!(close(a.area, 4.0 * cell_area) && close(b.area, 9.0 * cell_area));
    let d = |area: f64| (4.0 * area / std::f64::consts::PI).sqrt();
    assert!(close(a.equivalent_diameter, d(4.0 * cell_area)));
    assert!(close(b.equivalent_diameter, d(9.0 * cell_area)));
    assert_eq!(
        s.diameters,
        vec![a.equivalent_diameter, b.equivalent_diameter]
    );
    // Centroids: the centre of the squares, columns 1–2 → x = 2 · 0.5, rows 1–2 → y = 2 · 0.25;
    // columns 5–7 → x = 6.5 · 0.5, rows 3–5 → y = 4.5 · 0.25.
    assert!(close(a.centroid[0], 1.0) && close(a.centroid[1], 0.5));
    assert!(close(b.centroid[0], 3.25) && close(b.centroid[1], 1.125));
    assert!(close(a.mean_solids_fraction, 0.1));
    assert!(close(b.mean_solids_fraction, 0.01));
    assert_eq!((a.columns, a.rows), ([1, 2], [1, 2]));
    assert_eq!((b.columns, b.rows), ([5, 7], [3, 5]));
    assert!(!a.touches_top && !b.touches_top);
    assert_eq!(s.largest.as_ref(), Some(b));
    // f32 fields give the same voids.
    let eps32: Vec<f32> = eps.iter().map(|&v| v as f32).collect();
    let s32 = detect_bubbles(&eps32, &grid, &BubbleOptions::default()).unwrap();
    assert_eq!(s32.count, 2);
    assert_eq!((s32.bubbles[0].cells, s32.bubbles[1].cells), (4, 9));
}

#[test]
fn diagonal_contact_is_two_voids() {
    let (grid, mut eps) = bed(4, 4);
    eps[grid.cell(1, 1)] = 0.0;
    eps[grid.cell(2, 2)] = 0.0;
    let voids = find_voids(&eps, &grid, 0.3).unwrap();
    assert_eq!(voids.len(), 2);
    assert_eq!(voids[0].cells, 1);
    assert_eq!(voids[1].cells, 1);
    // A face-sharing neighbour joins them: (2, 1) touches both.
    eps[grid.cell(2, 1)] = 0.0;
    let voids = find_voids(&eps, &grid, 0.3).unwrap();
    assert_eq!(voids.len(), 1);
    assert_eq!(voids[0].cells, 3);
}

#[test]
fn void_touching_the_top_is_excluded() {
    // A freeboard (top two rows empty) with a bubble erupting into it (column 2, rows 3–5),
    // and a separate bubble lower down.
    let (grid, mut eps) = bed(6, 8);
    fill(&mut eps, &grid, 0..6, 6..8, 0.0);
    fill(&mut eps, &grid, 2..3, 3..6, 0.05);
    fill(&mut eps, &grid, 4..5, 1..2, 0.05);
    let s = detect_bubbles(&eps, &grid, &BubbleOptions::default()).unwrap();
    assert_eq!(s.count, 1);
    assert_eq!(s.bubbles[0].cells, 1);
    assert_eq!(s.excluded.len(), 1);
    assert!(s.excluded[0].touches_top);
    assert_eq!(s.excluded[0].cells, 12 + 3);
    // Counted when asked for.
    let all = detect_bubbles(
        &eps,
        &grid,
        &BubbleOptions {
            include_top: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(all.count, 2);
    assert!(all.excluded.is_empty());
    assert_eq!(all.largest.unwrap().cells, 15);
}

#[test]
fn all_emulsion_has_no_bubbles() {
    let (grid, eps) = bed(5, 5);
    let s = detect_bubbles(&eps, &grid, &BubbleOptions::default()).unwrap();
    assert_eq!(s.threshold, EMULSION);
    assert_eq!(s.count, 0);
    assert!(s.bubbles.is_empty() && s.excluded.is_empty() && s.diameters.is_empty());
    assert_eq!(s.largest, None);
    // An explicit threshold below every value: nothing is void either.
    let s = detect_bubbles(
        &eps,
        &grid,
        &BubbleOptions {
            threshold: Some(0.3),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(s.count, 0);
}

#[test]
fn voids_below_the_minimum_size_are_no_bubbles() {
    // 12 × 12 cells of 0.5 × 0.25 m: a 1-cell void, a 2 × 2 one and a 4 × 4 one.
    let (grid, mut eps) = bed(12, 12);
    eps[grid.cell(1, 1)] = 0.0;
    fill(&mut eps, &grid, 4..6, 1..3, 0.0);
    fill(&mut eps, &grid, 2..6, 6..10, 0.0);
    let options = |min_cells, min_diameter| BubbleOptions {
        threshold: Some(0.3),
        min_cells,
        min_diameter,
        ..Default::default()
    };
    let all = detect_bubbles(&eps, &grid, &options(0, 0.0)).unwrap();
    assert_eq!((all.count, all.small_voids), (3, 0));
    // Four cells at least: the single cell goes.
    let s = detect_bubbles(&eps, &grid, &options(4, 0.0)).unwrap();
    assert_eq!((s.count, s.small_voids), (2, 1));
    assert_eq!((s.bubbles[0].cells, s.bubbles[1].cells), (4, 16));
    // A diameter between the 2 × 2 void's and the 4 × 4 one's leaves the larger alone.
    let cell_area = 0.5 * 0.25;
    let d4 = (4.0 * 4.0 * cell_area / std::f64::consts::PI).sqrt();
    let d16 = (4.0 * 16.0 * cell_area / std::f64::consts::PI).sqrt();
    let s = detect_bubbles(&eps, &grid, &options(4, 0.5 * (d4 + d16))).unwrap();
    assert_eq!((s.count, s.small_voids), (1, 2));
    assert_eq!(s.largest.unwrap().cells, 16);
    // The diameter bound is inclusive: exactly d4 keeps the 2 × 2 void.
    let s = detect_bubbles(&eps, &grid, &options(1, d4 * (1.0 - 1e-12))).unwrap();
    assert_eq!((s.count, s.small_voids), (2, 1));
}

#[test]
fn interior_solids_fraction_leaves_the_rim_out() {
    // A 5 × 5 void (threshold 0.3): rim cells at 0.25, the 3 × 3 interior at 0.05.
    let (grid, mut eps) = bed(9, 9);
    fill(&mut eps, &grid, 2..7, 2..7, 0.25);
    fill(&mut eps, &grid, 3..6, 3..6, 0.05);
    let v = &find_voids(&eps, &grid, 0.3).unwrap()[0];
    assert_eq!((v.cells, v.enclosed_cells, v.interior_cells), (25, 0, 9));
    assert!(close(v.interior_solids_fraction, 0.05));
    assert!(close(
        v.mean_solids_fraction,
        (16.0 * 0.25 + 9.0 * 0.05) / 25.0
    ));
    // A void two cells wide has no interior.
    let (grid, mut eps) = bed(6, 6);
    fill(&mut eps, &grid, 1..3, 1..5, 0.1);
    let v = &find_voids(&eps, &grid, 0.3).unwrap()[0];
    assert_eq!(v.interior_cells, 0);
    assert!(v.interior_solids_fraction.is_nan());
}

#[test]
fn solids_a_bubble_encloses_count_inside_it() {
    // A 7 × 7 bubble whose void is a one-cell ring around a 5 × 5 cluster of solids at
    // 0.55 falling through it: the region is 7 × 7, its interior the cluster, so the
    // solids inside exceed the threshold, which a mean over void cells never could.
    let (grid, mut eps) = bed(11, 11);
    fill(&mut eps, &grid, 2..9, 2..9, 0.1);
    fill(&mut eps, &grid, 3..8, 3..8, 0.55);
    let s = detect_bubbles(
        &eps,
        &grid,
        &BubbleOptions {
            threshold: Some(0.3),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(s.count, 1);
    let v = &s.bubbles[0];
    assert_eq!((v.cells, v.enclosed_cells, v.interior_cells), (24, 25, 25));
    assert!(close(v.interior_solids_fraction, 0.55));
    assert!(v.mean_solids_fraction < 0.3);
    assert!(close(interior_solids_fraction(&s.bubbles), 0.55));
    // Opened to the emulsion outside by one cell of the ring, the cluster is no longer
    // enclosed: the region is the ring alone, without an interior.
    eps[grid.cell(5, 2)] = EMULSION;
    let v = &find_voids(&eps, &grid, 0.3).unwrap()[0];
    assert_eq!((v.cells, v.enclosed_cells, v.interior_cells), (23, 0, 0));
}

#[test]
fn a_wall_is_no_rim() {
    // A 3 × 4 void against the left wall: its cells at i = 0 are interior unless they
    // touch emulsion, so the interior is column 0–1 of rows 1–2.
    let (grid, mut eps) = bed(6, 6);
    fill(&mut eps, &grid, 0..3, 1..5, 0.1);
    eps[grid.cell(0, 2)] = 0.02;
    let v = &find_voids(&eps, &grid, 0.3).unwrap()[0];
    assert_eq!(v.interior_cells, 4);
    assert!(close(v.interior_solids_fraction, (3.0 * 0.1 + 0.02) / 4.0));
}

#[test]
fn interior_mean_weighs_bubbles_by_their_interior_cells() {
    // Two 5 × 5 voids of interior 9 cells at 0.0 and a 7 × 7 one of 25 at 0.2; a thin void
    // (no interior) changes nothing.
    let (grid, mut eps) = bed(30, 10);
    fill(&mut eps, &grid, 1..6, 1..6, 0.1);
    fill(&mut eps, &grid, 2..5, 2..5, 0.0);
    fill(&mut eps, &grid, 8..15, 1..8, 0.2);
    fill(&mut eps, &grid, 20..22, 1..8, 0.1);
    let s = detect_bubbles(
        &eps,
        &grid,
        &BubbleOptions {
            threshold: Some(0.3),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(s.count, 3);
    assert!(close(
        interior_solids_fraction(&s.bubbles),
        25.0 * 0.2 / 34.0
    ));
    assert!(interior_solids_fraction(&[]).is_nan());
}

#[test]
fn bubble_cells_leave_out_what_the_detection_leaves_out() {
    // The freeboard (top two rows) with a bubble erupting into it, a single-cell void and a
    // 3 × 3 bubble: only the last one's cells are bubble cells.
    let (grid, mut eps) = bed(8, 10);
    fill(&mut eps, &grid, 0..8, 8..10, 0.0);
    fill(&mut eps, &grid, 2..3, 5..8, 0.05);
    eps[grid.cell(6, 6)] = 0.1;
    fill(&mut eps, &grid, 4..7, 1..4, 0.1);
    let options = BubbleOptions {
        threshold: Some(0.3),
        min_cells: 4,
        ..Default::default()
    };
    let (s, cells) = detect_bubbles_with_cells(&eps, &grid, &options).unwrap();
    assert_eq!((s.count, s.small_voids, s.excluded.len()), (1, 1, 1));
    let marked: Vec<usize> = (0..cells.len()).filter(|&c| cells[c]).collect();
    let mut want = Vec::new();
    for j in 1..4 {
        for i in 4..7 {
            want.push(grid.cell(i, j));
        }
    }
    want.sort();
    assert_eq!(marked, want);
    assert_eq!(marked.len(), s.bubbles[0].cells);
    // With the freeboard counted its cells are marked too.
    let (_, cells) = detect_bubbles_with_cells(
        &eps,
        &grid,
        &BubbleOptions {
            include_top: true,
            ..options
        },
    )
    .unwrap();
    assert_eq!(cells.iter().filter(|&&c| c).count(), 9 + 16 + 3);
}

#[test]
fn field_must_fit_the_grid() {
    let (grid, eps) = bed(3, 3);
    let e = find_voids(&eps[..8], &grid, 0.3).unwrap_err().to_string();
    assert!(e.contains("8 values for a 3 x 3 grid"), "{e}");
}

#[test]
fn a_void_without_interior_survives_a_json_round_trip() {
    // A checkpoint's header is JSON, which writes the NaN interior εp of a thin void as null:
    // it must read back (as NaN), or the checkpoint cannot be restarted.
    let text = r#"{"cells":15,"area":0.000375,"equivalent_diameter":0.02185,"centroid":[0.394,0.0685],"mean_solids_fraction":0.2036,"enclosed_cells":0,"interior_cells":0,"interior_solids_fraction":null,"touches_top":false,"columns":[74,82],"rows":[12,14]}"#;
    let v: Void = serde_json::from_str(text).unwrap();
    assert!(v.interior_solids_fraction.is_nan());
    let again: Void = serde_json::from_str(&serde_json::to_string(&v).unwrap()).unwrap();
    assert!(again.interior_solids_fraction.is_nan());
    assert_eq!(again.cells, 15);
}
