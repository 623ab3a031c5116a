// The scope: the last SPAN_POINTS samples of the chosen channels, one per frame (uPlot), one y-axis per
// unit (N, mm, deg, …) with its label, a legend with live values, two cursors (click: A, shift-click: B)
// with Δt and Δy, and the trigger's captured window shown in place of the live trace until "Live".
// Drag to zoom (the x range holds while samples arrive), double-click to reset; pause freezes the plot.
const SPAN_POINTS = 900;          // samples kept: 30 s at 30 frames/s
const COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
                 "#bcbd22", "#17becf", "#000000", "#aa0088"];

// Readouts in fixed decimals per unit (0.1 µm, 0.1 mdeg, 1 mN, ...): noise of 1e-13 mm/s reads 0.000.
const DECIMALS = { mm: 4, deg: 4, "mm/s": 3, "deg/s": 3, N: 3, "m/s²": 4, s: 4 };
const fmt = (v, unit) => {
  if (v === null || v === undefined || Number.isNaN(v)) return "—";
  const text = unit in DECIMALS ? Number(v).toFixed(DECIMALS[unit]) : Number(v).toPrecision(6);
  return /^-0(\.0*)?$/.test(text) ? text.slice(1) : text;
};

// Tick labels with as many decimals as the tick step needs (never "0.012 / 0.012" for a narrow range
// or "-0"): the step's own decimal places, plus one where the ticks are not whole multiples of it.
export function tickLabels(splits) {
  const finite = splits.filter((v) => Number.isFinite(v));
  if (finite.length < 2) return splits.map((v) => fmt(v));
  const step = Math.min(...finite.slice(1).map((v, i) => Math.abs(v - finite[i])).filter((d) => d > 0));
  let decimals = Math.max(0, Math.ceil(-Math.log10(step) - 1e-9));
  const distinct = (d) => new Set(finite.map((v) => v.toFixed(d))).size === finite.length;
  while (!distinct(decimals) && decimals < 15) decimals += 1;
  return splits.map((v) => {
    const text = v.toFixed(decimals);
    return /^-0(\.0*)?$/.test(text) ? text.slice(1) : text;
  });
}

export class ScopePlot {
  constructor(container, legend, cursors) {
    this.container = container;
    this.legend = legend;
    this.cursorBox = cursors;
    this.paused = false;
    this.zoomed = false;           // a drag-zoom holds the x range until a double-click resets it
    this.channels = [];
    this.units = [];
    this.captured = null;          // a captured window on show (live samples keep being collected)
    this.cursors = { A: null, B: null };   // controller times, s
    container.addEventListener("dblclick", () => { this.zoomed = false; });
    this.data = [[]];
    this.plot = null;
  }

  rebuild(channels, units) {
    this.channels = channels;
    this.units = units;
    this.data = [[], ...channels.map(() => [])];
    if (this.plot) this.plot.destroy();
    const scaleOf = (u) => u || "value";
    const distinct = [...new Set(units.map(scaleOf))];
    const series = [{ label: "t (s)" }, ...channels.map((c, k) => ({
      label: units[k] ? `${c} [${units[k]}]` : c, stroke: COLOURS[k % COLOURS.length], width: 1.2,
      scale: scaleOf(units[k]) }))];
    const axes = [{ label: "controller time (s)", values: (u, splits) => tickLabels(splits) },
      ...distinct.map((u, k) => ({ scale: u, label: u, side: k % 2 === 0 ? 3 : 1, grid: { show: k === 0 },
                                   size: 64, values: (plot, splits) => tickLabels(splits) }))];
    const scales = { x: { time: false } };
    for (const u of distinct) scales[u] = { auto: true };
    this.plot = new uPlot({
      width: Math.max(this.container.clientWidth, 300), height: 240, series, scales, axes,
      legend: { show: false },
      cursor: { drag: { x: true, y: false } },
      hooks: {
        setSelect: [(u) => { if (u.select.width > 0) this.zoomed = true; }],
        draw: [(u) => this.drawCursors(u)],
      },
    }, this.data, this.container);
    this.plot.over.addEventListener("click", (ev) => {
      const t = this.plot.posToVal(ev.offsetX, "x");
      this.cursors[ev.shiftKey ? "B" : "A"] = t;
      this.plot.redraw(false);
      this.showCursors();
    });
    this.showLegend(channels.map(() => null));
  }

  shown() { return this.captured || this.data; }

  push(sample) {
    if (!sample) return;
    if (sample.channels.join("|") !== this.channels.join("|")) this.rebuild(sample.channels, sample.units || []);
    this.data[0].push(sample.time_s);
    sample.values.forEach((v, k) => this.data[k + 1].push(v));
    if (this.data[0].length > SPAN_POINTS) for (const column of this.data) column.shift();
    this.showLegend(sample.values);
    if (this.paused || this.captured) return;
    this.plot.setData(this.data, !this.zoomed);
  }

  showCapture(capture) {
    if (capture.channels.join("|") !== this.channels.join("|")) this.rebuild(capture.channels, capture.units);
    this.captured = [capture.time_s, ...capture.values];
    this.zoomed = false;
    this.plot.setData(this.captured, true);
    this.showCursors();
  }

  live() {
    this.captured = null;
    this.plot.setData(this.data, true);
  }

  showLegend(values) {
    this.legend.innerHTML = "";
    this.channels.forEach((c, k) => {
      const item = document.createElement("span");
      item.className = "legend-item";
      item.style.color = COLOURS[k % COLOURS.length];
      item.dataset.channel = c;
      item.textContent = `${c} = ${fmt(values[k], this.units[k])}${this.units[k] ? " " + this.units[k] : ""}`;
      this.legend.appendChild(item);
    });
  }

  valueAt(t) {
    const d = this.shown();
    if (!d[0].length || t === null) return null;
    let best = 0;
    d[0].forEach((x, i) => { if (Math.abs(x - t) < Math.abs(d[0][best] - t)) best = i; });
    return d.slice(1).map((col) => col[best]);
  }

  showCursors() {
    const { A, B } = this.cursors;
    const a = this.valueAt(A), b = this.valueAt(B);
    const lines = [];
    if (A !== null) lines.push(`A: t = ${fmt(A)} s`);
    if (B !== null) lines.push(`B: t = ${fmt(B)} s`);
    if (a && b) {
      lines.push(`Δt = ${fmt(B - A)} s`);
      this.channels.forEach((c, k) => {
        const dy = a[k] === null || b[k] === null ? null : b[k] - a[k];
        lines.push(`Δ${c} = ${fmt(dy, this.units[k])}${this.units[k] ? " " + this.units[k] : ""}`);
      });
    }
    this.cursorBox.textContent = lines.join(" · ");
  }

  drawCursors(u) {
    const ctx = u.ctx;
    for (const [name, t] of Object.entries(this.cursors)) {
      if (t === null) continue;
      const x = u.valToPos(t, "x", true);
      ctx.save();
      ctx.strokeStyle = name === "A" ? "#e0a000" : "#00a0a0";
      ctx.setLineDash([4, 3]);
      ctx.beginPath();
      ctx.moveTo(x, u.bbox.top);
      ctx.lineTo(x, u.bbox.top + u.bbox.height);
      ctx.stroke();
      ctx.fillStyle = ctx.strokeStyle;
      ctx.fillText(name, x + 3, u.bbox.top + 12);
      ctx.restore();
    }
  }
}
