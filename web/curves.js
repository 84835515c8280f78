// The training curves: return and flow time per finished episode against environment steps, as uPlot charts or on a plain canvas.
//
// `run` is the training state (`points`, `totalSteps`, `globalStep`, `cap`); `uPlot` the plotting
// library, or null when `web/node_modules` lacks it.

/** The two uPlot charts of a run (return, flow time), made on the first draw after `resetCurves`. */
let charts = null;

/** Forgets the charts of the last run. */
export function resetCurves() {
  if (!charts) return;
  charts.ret.destroy();
  charts.flow.destroy();
  charts = null;
}

/** A round step near `span / n`: 1, 2 or 5 times a power of ten. */
function roundStep(span, n) {
  const raw = span / n;
  const power = 10 ** Math.floor(Math.log10(raw));
  return [1, 2, 5, 10].map((m) => m * power).find((step) => step >= raw * (1 - 1e-9));
}

/** A chart's y scale: `[min, max]` widened to round values, never empty, so its axis has several ticks. */
export function roundRange(min, max) {
  if (!Number.isFinite(min) || !Number.isFinite(max)) return [0, 1];
  if (min === max) {
    const pad = Math.max(1, Math.abs(min) * 0.1);
    [min, max] = [min - pad, max + pad];
  }
  const step = roundStep(max - min, 4);
  return [Math.floor(min / step) * step, Math.ceil(max / step) * step];
}

/** Ticks at round values from `min` to `max`, both ends among them when they are round. */
export function roundTicks(min, max) {
  const step = roundStep(max - min || 1, 4);
  const ticks = [];
  for (let k = Math.ceil(min / step - 1e-9); k * step <= max + step * 1e-9; k += 1) ticks.push(Number((k * step).toPrecision(12)));
  return ticks;
}

/** Each chart's y axis as drawn: its ticks and the colour of its text (the browser tests read it). */
export function chartAxes() {
  if (!charts) return null;
  const axis = (u) => ({ ticks: [...(u.axes[1]._splits ?? [])], color: typeof u.axes[1].stroke === 'function' ? u.axes[1].stroke(u, 1) : u.axes[1].stroke });
  return { ret: axis(charts.ret), flow: axis(charts.flow) };
}

/** A running mean over the last `k` values, so the trend shows through the noise. */
function runningMean(ys, k = 10) {
  return ys.map((_, i) => {
    const window = ys.slice(Math.max(0, i - k + 1), i + 1);
    return window.reduce((a, y) => a + y, 0) / window.length;
  });
}

/** Draws the curves: uPlot charts in `host`, else on `canvas`, whose `data-points` counts the points. */
export function drawCurves({ canvas, host, uPlot, run, palette }) {
  canvas.dataset.points = String(run.points.length);
  if (uPlot) {
    canvas.hidden = true;
    drawCharts(host, uPlot, run, palette);
  } else {
    drawCanvas(canvas, run, palette);
  }
}

function drawCharts(host, uPlot, run, palette) {
  const xs = run.points.map((p) => p.x);
  const data = (key) => {
    const ys = run.points.map((p) => p[key]);
    return [xs, ys, runningMean(ys)];
  };
  if (!charts) {
    host.replaceChildren();
    // The axes' text in the page's text colour, the grid in its line colour: readable on the dark panel.
    const axis = (label) => ({ label, stroke: palette.text, grid: { stroke: palette.line }, ticks: { stroke: palette.line } });
    const chart = (title, unit, color, range) => new uPlot({
      title, width: 640, height: 180,
      scales: { x: { time: false, range: () => [0, Math.max(1, run.totalSteps)] }, y: { range } },
      axes: [axis('environment steps trained'), { ...axis(unit), splits: (u, i, min, max) => roundTicks(min, max) }],
      series: [
        { label: 'steps' },
        { label: 'episode', stroke: color, paths: () => null, points: { show: true, size: 4, fill: color } },
        { label: 'mean of the last 10', stroke: color, width: 2, points: { show: false } },
      ],
    }, [[], [], []], host);
    charts = {
      ret: chart('Return per episode', 'return', palette.coop, (u, min, max) => roundRange(min, max)),
      // Flow time runs from 0 to the episode cap: an episode that did not find every target
      // shows at the cap, so the scale does not jump with the noise.
      flow: chart('Flow time per episode (the cap when not every target was found)', 'steps', palette.found, () => [0, run.cap]),
    };
  }
  charts.ret.setData(data('ret'));
  charts.flow.setData(data('flow'));
}

/** Return and flow time per finished episode, with a running mean, on one canvas. */
function drawCanvas(canvas, run, palette) {
  const g = canvas.getContext('2d');
  const { width: w, height: h } = canvas;
  g.fillStyle = palette.floor;
  g.fillRect(0, 0, w, h);
  const half = h / 2;
  // The x axis grows with the run, so early points are not crammed at the left.
  const xMax = Math.max(1, run.globalStep, ...run.points.map((p) => p.x));
  const series = [
    { key: 'ret', label: 'return', color: palette.coop, top: 0 },
    { key: 'flow', label: 'flow time (episode length if not all found)', color: palette.found, top: half },
  ];
  g.font = '11px system-ui, sans-serif';
  g.textBaseline = 'top';
  for (const { key, label, color, top } of series) {
    const ys = run.points.map((p) => p[key]);
    const lo = ys.length ? Math.min(...ys) : 0;
    const hi = ys.length ? Math.max(...ys) : 1;
    const span = hi - lo || 1;
    const px = (x) => 30 + ((w - 36) * x) / xMax;
    const py = (y) => top + half - 6 - ((half - 22) * (y - lo)) / span;
    g.strokeStyle = palette.grid;
    g.strokeRect(30.5, top + 16.5, w - 36, half - 22);
    g.fillStyle = palette.text;
    g.fillText(`${label}  [${lo.toFixed(1)} .. ${hi.toFixed(1)}]`, 32, top + 2);
    g.fillStyle = color;
    for (const p of run.points) g.fillRect(px(p.x) - 1.5, py(p[key]) - 1.5, 3, 3);
    g.strokeStyle = color;
    g.beginPath();
    runningMean(ys).forEach((mean, i) => {
      const x = px(run.points[i].x);
      if (i === 0) g.moveTo(x, py(mean)); else g.lineTo(x, py(mean));
    });
    g.stroke();
  }
}
