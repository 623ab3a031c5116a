// The scope: the last SPAN_POINTS samples of the chosen channels, one per frame (uPlot). Drag to zoom
// (the x range holds while samples arrive), double-click to reset; pause freezes the plot.
const SPAN_POINTS = 900;          // samples kept: 30 s at 30 frames/s
const COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
                 "#bcbd22", "#17becf", "#000000", "#aa0088"];

export class ScopePlot {
  constructor(container) {
    this.container = container;
    this.paused = false;
    this.zoomed = false;           // a drag-zoom holds the x range until a double-click resets it
    this.channels = [];
    container.addEventListener("dblclick", () => { this.zoomed = false; });
    this.data = [[]];
    this.plot = null;
  }

  rebuild(channels) {
    this.channels = channels;
    this.data = [[], ...channels.map(() => [])];
    if (this.plot) this.plot.destroy();
    const series = [{ label: "t (s)" }, ...channels.map((c, k) => ({ label: c, stroke: COLOURS[k % COLOURS.length], width: 1.2 }))];
    this.plot = new uPlot({
      width: Math.max(this.container.clientWidth, 300), height: 220, series,
      scales: { x: { time: false } },
      cursor: { drag: { x: true, y: false } },
      hooks: { setSelect: [(u) => { if (u.select.width > 0) this.zoomed = true; }] },
      axes: [{ label: "controller time (s)" }, {}],
    }, this.data, this.container);
  }

  push(sample) {
    if (!sample) return;
    if (sample.channels.join("|") !== this.channels.join("|")) this.rebuild(sample.channels);
    if (this.paused) return;
    this.data[0].push(sample.time_s);
    sample.values.forEach((v, k) => this.data[k + 1].push(v));
    if (this.data[0].length > SPAN_POINTS) for (const column of this.data) column.shift();
    this.plot.setData(this.data, !this.zoomed);
  }
}
