//! The reproduction's figures as SVG (plotters): agent trajectories at an early, middle and final
//! training stage for cases I vs II and III vs IV (the paper's Figs. 3 and 4), training curves, and
//! a bar chart of flow times per case and map, and the shared searcher beside the planners by team
//! size and by held-out set.

use std::path::Path;

use adversar::eval::{EvalConfig, Trajectory};
use adversar::train::Case;
use adversar::{Cell, Map, Pos, Role};
use anyhow::Result;
use plotters::prelude::*;

use super::layout::{self, Layout};
use super::names::MapRole;
use super::plan::{Plan, RunId};
use super::results::Results;
use super::run::play_case;
use crate::cmd_train::snapshot_dir;

/// Steps of the one recorded episode drawn in a trajectory panel.
pub const TRAJECTORY_CAP: u32 = 3000;
const AGENT_COLOURS: [RGBColor; 3] = [RGBColor(230, 180, 0), RGBColor(30, 160, 60), RGBColor(40, 80, 220)];
const STAGES: [&str; 3] = ["early (10%)", "middle (50%)", "final"];

/// Draws every figure the plan has data for; returns their paths relative to the output folder.
pub fn draw(plan: &Plan, results: &Results) -> Result<Vec<String>> {
    let dir = plan.folder.figures_dir();
    layout::create_dir(&dir)?;
    let mut out = Vec::new();
    bars(&dir.join("flow_times.svg"), results)?;
    out.push(Layout::figure_name("flow_times.svg"));
    curves(&dir.join("training_curves.svg"), plan)?;
    out.push(Layout::figure_name("training_curves.svg"));
    if let Some(shared) = &results.shared {
        shared_figure(&dir.join("shared.svg"), shared)?;
        out.push(Layout::figure_name("shared.svg"));
    }
    if let Some(&seed) = plan.seeds.first() {
        for (a, b, name) in
            [(Case::I, Case::Ii, "trajectories_i_vs_ii.svg"), (Case::Iii, Case::Iv, "trajectories_iii_vs_iv.svg")]
        {
            if plan.cases.contains(&a) && plan.cases.contains(&b) {
                trajectories(&dir.join(name), plan, [RunId { case: a, seed }, RunId { case: b, seed }])?;
                out.push(Layout::figure_name(name));
            }
        }
    }
    Ok(out)
}

/// Bar chart: mean flow time (log scale) per case and map, with the spread across seeds.
fn bars(path: &Path, results: &Results) -> Result<()> {
    let root = SVGBackend::new(path, (1000, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let n = results.cases.len().max(1) as f64;
    let cap = f64::from(results.cap) * 1.5;
    let mut chart = ChartBuilder::on(&root)
        .caption("Mean flow time per case and map (log scale; cap 18000)", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(0f64..n, (1f64..cap).log_scale())?;
    chart.configure_mesh().disable_x_mesh().x_labels(0).y_desc("flow time (steps)").draw()?;
    let colour = |role: &str| match role {
        "map_a" => RGBColor(70, 130, 180),
        "map_b" => RGBColor(220, 120, 50),
        _ => RGBColor(150, 150, 150),
    };
    for (k, row) in results.cases.iter().enumerate() {
        let x = k as f64;
        let m = row.flow_time.mean.max(1.0);
        chart.draw_series(std::iter::once(Rectangle::new(
            [(x + 0.15, 1.0), (x + 0.85, m)],
            colour(&row.map_role).filled(),
        )))?;
        let (lo, hi) = ((m - row.flow_time.std).max(1.0), m + row.flow_time.std);
        chart.draw_series(std::iter::once(PathElement::new(vec![(x + 0.5, lo), (x + 0.5, hi)], BLACK)))?;
        if let Some(p) = row.paper.as_ref().and_then(|p| p.value) {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x + 0.1, p), (x + 0.9, p)],
                RED.stroke_width(2),
            )))?;
        }
        let label = format!("{} {}", row.who, row.map_role.replace("training", "train"));
        chart.draw_series(std::iter::once(Text::new(label, (x + 0.2, 1.3), ("sans-serif", 12))))?;
    }
    chart.draw_series(std::iter::once(Text::new(
        "red line: the paper's number",
        (0.1, cap / 2.0),
        ("sans-serif", 13).into_font().color(&RED),
    )))?;
    root.present()?;
    Ok(())
}

/// The shared searcher beside the planners and the oracle: mean flow time by team size (left, with
/// the spread across seeds) and by held-out set (right), both on a log scale.
fn shared_figure(path: &Path, shared: &super::results::Shared) -> Result<()> {
    use adversar::experiment::held_out::report::SummaryRow;
    let root = SVGBackend::new(path, (1200, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let (left, right) = root.split_horizontally(480);
    let colours = [
        RGBColor(200, 60, 60),
        RGBColor(120, 120, 120),
        RGBColor(150, 110, 40),
        RGBColor(40, 90, 200),
        RGBColor(40, 150, 90),
    ];
    let names = adversar::experiment::Searcher::IN_TABLES.map(adversar::experiment::Searcher::name);
    // Each row's five means (shared, then the planners) and the oracle.
    let means = |row: &SummaryRow| -> Vec<Option<f64>> {
        std::iter::once(row.shared.map(|s| s.mean)).chain(row.planners.iter().map(|p| p.1.map(|s| s.mean))).collect()
    };
    let rows = [&shared.tables.by_team, &shared.tables.by_set];
    let top = rows.iter().flat_map(|r| r.iter()).flat_map(|row| means(row).into_iter().flatten()).fold(10.0, f64::max);
    let range = (1f64..top * 1.5).log_scale();
    let team = &shared.tables.by_team;
    let mut chart = ChartBuilder::on(&left)
        .caption("Mean flow time by team size (held-out sets)", ("sans-serif", 16))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.5f64..team.len() as f64 + 0.5, range.clone())?;
    chart
        .configure_mesh()
        .x_labels(team.len())
        .x_label_formatter(&|x| team.get((*x as usize).wrapping_sub(1)).map_or(String::new(), |r| r.group.clone()))
        .y_desc("flow time (steps)")
        .draw()?;
    for (k, (name, colour)) in names.iter().zip(colours).enumerate() {
        let points: Vec<(f64, f64)> =
            team.iter().enumerate().filter_map(|(i, row)| Some((i as f64 + 1.0, means(row)[k]?.max(1.0)))).collect();
        chart
            .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], colour.stroke_width(2)));
        chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
    }
    for (i, row) in team.iter().enumerate() {
        if let Some(s) = row.shared {
            let x = i as f64 + 1.0;
            let (lo, hi) = ((s.mean - s.std).max(1.0), s.mean + s.std);
            chart.draw_series(std::iter::once(PathElement::new(vec![(x, lo), (x, hi)], colours[0])))?;
        }
    }
    let oracle: Vec<(f64, f64)> =
        team.iter().enumerate().filter_map(|(i, r)| Some((i as f64 + 1.0, r.oracle?.max(1.0)))).collect();
    chart
        .draw_series(LineSeries::new(oracle, BLACK.stroke_width(1)))?
        .label("oracle")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], BLACK));
    // Flow times fall with the team: the upper right is where no line runs.
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    let sets = &shared.tables.by_set;
    let mut chart = ChartBuilder::on(&right)
        .caption("Mean flow time by held-out set (colours as on the left)", ("sans-serif", 16))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..sets.len().max(1) as f64, range)?;
    chart.configure_mesh().disable_x_mesh().x_labels(0).y_desc("flow time (steps)").draw()?;
    for (i, row) in sets.iter().enumerate() {
        let x = i as f64;
        for (k, m) in means(row).into_iter().enumerate() {
            let Some(m) = m else { continue };
            let width = 0.8 / names.len() as f64;
            let x0 = x + 0.1 + width * k as f64;
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x0, 1.0), (x0 + width, m.max(1.0))],
                colours[k].filled(),
            )))?;
        }
        chart.draw_series(std::iter::once(Text::new(row.group.clone(), (x + 0.1, 1.2), ("sans-serif", 11))))?;
    }
    root.present()?;
    Ok(())
}

/// Training curves: episodic return against environment steps, one panel per case, a line per seed.
fn curves(path: &Path, plan: &Plan) -> Result<()> {
    let root = SVGBackend::new(path, (1000, 700)).into_drawing_area();
    root.fill(&WHITE)?;
    let cases: Vec<Case> = Case::ALL.into_iter().filter(|c| plan.runs.iter().any(|r| r.case == *c)).collect();
    let panels = root.split_evenly((2, 2));
    for (case, area) in cases.iter().zip(panels.iter()) {
        let series: Vec<(u64, Vec<(f64, f64)>)> = plan
            .seeds
            .iter()
            .map(|&seed| (seed, returns(&layout::metrics_file(&RunId { case: *case, seed }.dir(&plan.folder)))))
            .collect();
        let all = series.iter().flat_map(|(_, s)| s.iter().map(|p| p.1));
        let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        let (lo, hi) = if lo.is_finite() && hi > lo { (lo, hi) } else { (0.0, 1.0) };
        let mut chart = ChartBuilder::on(area)
            .caption(format!("case {}: episodic return", case.name()), ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(0f64..plan.train.total_steps as f64, lo..hi)?;
        chart.configure_mesh().x_desc("environment steps").draw()?;
        for (k, (seed, points)) in series.into_iter().enumerate() {
            let colour = Palette99::pick(k).to_rgba();
            chart
                .draw_series(LineSeries::new(points, colour.stroke_width(2)))?
                .label(format!("seed {seed}"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], colour));
        }
        chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    }
    root.present()?;
    Ok(())
}

/// `(step, charts/episodic_return)` pairs of a metrics file, averaged per update interval.
fn returns(path: &Path) -> Vec<(f64, f64)> {
    let Ok(text) = std::fs::read_to_string(path) else { return Vec::new() };
    let mut out: Vec<(f64, f64, usize)> = Vec::new();
    for line in text.lines() {
        let Ok(v) = serde_json::from_str::<serde_json::Value>(line) else { continue };
        if v["name"] != "charts/episodic_return" {
            continue;
        }
        let (Some(step), Some(value)) = (v["global_step"].as_f64(), v["value"].as_f64()) else { continue };
        match out.last_mut() {
            // Episodes of one turn end within a few steps of each other: one point per turn.
            Some(last) if step - last.0 < 100.0 => {
                last.1 += value;
                last.2 += 1;
            }
            _ => out.push((step, value, 1)),
        }
    }
    out.into_iter().map(|(s, v, n)| (s, v / n as f64)).collect()
}

/// Two cases (rows) at three training stages (columns): one recorded inference episode on Map A.
fn trajectories(path: &Path, plan: &Plan, ids: [RunId; 2]) -> Result<()> {
    let map = plan.maps.iter().find(|m| m.role == MapRole::MapA).unwrap_or(&plan.maps[0]);
    let root = SVGBackend::new(path, (1200, 820)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((2, 3));
    let cfg = EvalConfig { envs: 1, cap: TRAJECTORY_CAP.min(plan.cap), seed: ids[0].seed, record: Some(0) };
    for (r, id) in ids.iter().enumerate() {
        let dir = id.dir(&plan.folder);
        let [early, middle] = plan.snapshots();
        let stages = [snapshot_dir(&dir, early), snapshot_dir(&dir, middle), dir.clone()];
        for (c, stage) in stages.iter().enumerate() {
            let report = play_case(stage, &plan.adversary_dir(*id), id.case, map, &cfg)?;
            let scenario = id.case.inference(&map.base(id.case)?)?;
            let title = format!(
                "case {} {}: {}",
                id.case.name(),
                STAGES[c],
                report.flow_times[0].map_or(format!("not done in {}", cfg.cap), |f| format!("flow time {f}"))
            );
            if let Some(t) = &report.trajectory {
                panel(&panels[r * 3 + c], &title, &scenario.map, &scenario.roles, t)?;
            }
        }
    }
    root.present()?;
    Ok(())
}

/// One recorded episode on its map: walls, every agent's path, the targets.
pub(crate) fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    map: &Map,
    roles: &[Role],
    t: &Trajectory,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let (rows, cols) = (map.rows() as f64, map.cols() as f64);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 14))
        .margin(6)
        .build_cartesian_2d(0f64..cols, rows..0f64)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let walls = (0..map.rows())
        .flat_map(|r| (0..map.cols()).map(move |c| (r, c)))
        .filter(|&(r, c)| map.cell(Pos::new(r, c)) == Cell::Wall);
    chart
        .draw_series(walls.map(|(r, c)| {
            Rectangle::new([(c as f64, r as f64), (c as f64 + 1.0, r as f64 + 1.0)], RGBColor(60, 60, 60).filled())
        }))
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    for (i, role) in roles.iter().enumerate() {
        let colour = if *role == Role::Adversary { AGENT_COLOURS[2] } else { AGENT_COLOURS[i % 2] };
        let points = t.positions.iter().map(|p| (f64::from(p[i][1]) + 0.5, f64::from(p[i][0]) + 0.5));
        chart
            .draw_series(LineSeries::new(points, colour.mix(0.7).stroke_width(2)))
            .map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    chart
        .draw_series(
            t.targets.iter().map(|p| Circle::new((f64::from(p[1]) + 0.5, f64::from(p[0]) + 0.5), 6, RED.filled())),
        )
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(())
}
