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
    const chart = (title, unit, color, range) => new uPlot({
      title, width: 640, height: 150,
      scales: { x: { time: false, range: () => [0, Math.max(1, run.totalSteps)] }, y: range ? { range } : { auto: true } },
      axes: [{ label: 'environment steps trained', stroke: palette.wall }, { label: unit, stroke: palette.wall }],
      series: [
        { label: 'steps' },
        { label: 'episode', stroke: color, paths: () => null, points: { show: true, size: 4, fill: color } },
        { label: 'mean of the last 10', stroke: color, width: 2, points: { show: false } },
      ],
    }, [[], [], []], host);
    charts = {
      ret: chart('Return per episode', 'return', palette.coop, null),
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
    g.fillStyle = palette.wall;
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
