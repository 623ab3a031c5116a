// The console page: one websocket; frames in, commands out. Every command is validated again on the
// server, which replies ok or with the reason it was refused.
import { View3D } from "./view3d.js";
import { ScopePlot } from "./scope.js";

const AXES = ["x", "y", "z", "a", "b", "c"];
const JOG_HOLD_MS = 150;   // hold-to-run heartbeat; the server halts a continuous jog after 500 ms without one
const $ = (id) => document.getElementById(id);

let socket = null;
let model = null;
let view = null;
let scope = null;
let nextId = 1;
const pending = new Map();
let jogTimer = null;
let previewTimer = null;
let lastFrame = null;
let captureShown = 0;
// The terminal's lines typed and its transcript survive a reload (this browser's localStorage).
const HISTORY_KEY = "hexaband.terminal.history", TRANSCRIPT_KEY = "hexaband.terminal.transcript";
const stored = (key) => { try { return JSON.parse(localStorage.getItem(key) || "[]"); } catch { return []; } };
const keep = (key, list, n) => { try { localStorage.setItem(key, JSON.stringify(list.slice(-n))); } catch { /* full */ } };
const terminalHistory = stored(HISTORY_KEY);
const transcript = stored(TRANSCRIPT_KEY);
let historyAt = terminalHistory.length;
let scopeFieldEdited = false;     // the channel field shows what the scope applies until someone types in it

// The log shows the console's event log (every command, refusal, fault and clear, kept by the server
// in JSON lines, so it survives a reload); page-only notes (not connected) are added in grey.
function log(text, bad = false) {
  addEvent({ wall: new Date().toISOString(), kind: bad ? "refusal" : "info", text, client: "page" });
}

function addEvent(e) {
  const line = document.createElement("div");
  const when = (e.wall || "").replace("T", " ").slice(0, 23);
  line.textContent = `${when} ${e.kind}${e.cmd ? " " + e.cmd : ""}: ${e.text}`;
  line.className = e.kind;
  line.dataset.kind = e.kind;
  line.hidden = $("events-faults").checked && !["fault", "clear"].includes(e.kind);
  $("log").prepend(line);
  while ($("log").childElementCount > 500) $("log").lastChild.remove();
}

function send(cmd, args = {}) {
  return new Promise((resolve) => {
    if (!socket || socket.readyState !== WebSocket.OPEN) {
      log(`${cmd}: not connected`, true);
      resolve({ ok: false, reason: "not connected" });
      return;
    }
    const id = nextId++;
    pending.set(id, resolve);
    socket.send(JSON.stringify({ id, cmd, ...args }));
  });
}

// Outcomes reach the log as events from the server; a refusal is also shown where it happened.
async function command(cmd, args = {}) {
  const reply = await send(cmd, args);
  if (!reply.ok && reply.reason === "not connected") log(`${cmd}: not connected`, true);
  return reply;
}

function connect() {
  const token = new URLSearchParams(location.search).get("token");
  const url = `ws://${location.host}/ws${token ? `?token=${encodeURIComponent(token)}` : ""}`;
  socket = new WebSocket(url);
  socket.onopen = () => {
    $("status").textContent = "connected";
    $("status").className = "status on";
    refreshBuffers();
  };
  socket.onclose = () => {
    $("status").textContent = "disconnected — reconnecting";
    $("status").className = "status off";
    for (const resolve of pending.values()) resolve({ ok: false, reason: "disconnected" });
    pending.clear();
    setTimeout(connect, 1000);
  };
  socket.onmessage = (event) => {
    const msg = JSON.parse(event.data);
    if (msg.type === "frame") onFrame(msg);
    else if (msg.type === "reply") {
      const resolve = pending.get(msg.id);
      pending.delete(msg.id);
      if (resolve) resolve(msg);
    } else if (msg.type === "model") onModel(msg);
    else if (msg.type === "event") addEvent(msg.event);
    else if (msg.type === "events") { $("log").innerHTML = ""; msg.items.forEach(addEvent); }
    else if (msg.type === "error") log(msg.reason, true);
  };
}

function onModel(m) {
  model = m;
  $("robot-name").textContent = m.robot;
  $("controller-url").textContent = m.controller;
  buildLamps(m);
  if (!view) {
    view = new View3D($("view3d"), $("view3d-note"));
    view.build(m);
  }
}

function buildLamps(m) {
  const table = $("lamps");
  table.innerHTML = "";
  const head = table.createTHead().insertRow();
  head.insertCell().outerHTML = "<th>axis</th>";
  for (const name of ["enabled", "moving", "in position", "homed", ...m.fault_bits]) {
    const th = document.createElement("th");
    th.className = "bit";
    th.textContent = name;
    head.appendChild(th);
  }
  const body = table.createTBody();
  m.axes.forEach((axis, k) => {
    const row = body.insertRow();
    row.insertCell().outerHTML = `<th>${m.axis_letters[k]} (${axis}) band ${k + 1}</th>`;
    for (const key of ["enabled", "moving", "in_position", "homed", ...m.fault_bits]) {
      const cell = row.insertCell();
      const lamp = document.createElement("span");
      lamp.className = "lamp" + (m.fault_bits.includes(key) ? " fault" : "");
      lamp.dataset.axis = String(k);
      lamp.dataset.bit = key;
      lamp.title = `${m.axis_letters[k]}: ${key}`;
      cell.appendChild(lamp);
    }
  });
}

const fmt = (v, d = 3) => (v === null || v === undefined ? "—" : v.toFixed(d));

function onFrame(f) {
  lastFrame = f;
  $("sim-time").textContent = f.time_s.toFixed(3);
  AXES.forEach((a, k) => {
    $(`cmd-${a}`).textContent = fmt(f.pose_command_mm_deg[k]);
    $(`fb-${a}`).textContent = fmt(f.pose_feedback_mm_deg[k]);
    $(`tw-${a}`).textContent = fmt(f.frames.tool_in_work_mm_deg[k]);
  });
  showLimits(f.limits);
  showOverride(f.override);
  showReference(f.reference);
  showTeach(f.teach);
  showTrigger(f.scope);
  const rows = $("bands").tBodies[0].rows;
  const m = f.motors || {};
  [[f.band_length_mm, 3], [f.band_force_n, 2], [f.following_error_um, 2], [m.rpos_mm || [], 4], [m.fpos_mm || [], 4],
   [m.fvel_mm_s || [], 3]].forEach(([values, d], r) => {
    while (rows[r].cells.length < 7) rows[r].insertCell();
    values.forEach((v, k) => { rows[r].cells[k + 1].textContent = fmt(v, d); });
  });
  for (const lamp of document.querySelectorAll("#lamps .lamp")) {
    const axis = f.axes[Number(lamp.dataset.axis)];
    const key = lamp.dataset.bit;
    const on = key in axis ? axis[key] : axis.faults[key];
    lamp.classList.toggle("on", Boolean(on));
  }
  $("estop-state").textContent = f.estop ? "E-stop: LATCHED" : "E-stop: clear";
  $("estop-state").classList.toggle("on", f.estop);
  document.body.dataset.moving = String(f.moving);
  if (view) view.update(f, model);
  if (scope) scope.push(f.scope);
  const field = $("scope-channels");
  if (f.scope && !scopeFieldEdited && document.activeElement !== field) field.value = f.scope.channels.join(", ");
  $("record-state").textContent = f.scope.recording ? `recording to ${f.scope.recording}` : "";
  $("btn-record").textContent = f.scope.recording ? "Stop recording" : "Record";
  showProgram(f.program);
}

const LIMIT_ROWS = [["free_length_mm", "free length mm"], ["force_n", "force N"], ["hinge_deg", "hinge °"],
                    ["cone_deg", "cone °"]];

function showLimits(limits) {
  const body = $("limits").tBodies[0];
  if (!body.rows.length) {
    for (const [, label] of LIMIT_ROWS) {
      const row = body.insertRow();
      row.insertCell().outerHTML = `<th>${label}</th>`;
      for (let k = 0; k < 6; k++) row.insertCell().innerHTML = '<span class="val"></span><span class="bar"></span>';
    }
  }
  LIMIT_ROWS.forEach(([key], r) => {
    limits.forEach((band, k) => {
      const e = band[key], cell = body.rows[r].cells[k + 1];
      const m = e.margin === null ? 0 : Math.max(Math.min(e.margin, 1), 0);
      cell.querySelector(".val").textContent = fmt(e.value, 1);
      const bar = cell.querySelector(".bar");
      bar.style.width = `${(100 * m).toFixed(0)}%`;
      // The colour says "near a limit" in the quantity's own unit (the server's NEAR), not a share of the span.
      bar.className = "bar" + (e.level === "limit" ? " bad" : e.level === "near" ? " warn" : "");
      cell.title = `${key}: ${fmt(e.value, 3)} in [${fmt(e.lo, 3)}, ${fmt(e.hi, 3)}], margin ${fmt(e.margin, 2)}`;
    });
  });
}

function showOverride(o) {
  const text = o.held ? "HOLD" : `${o.percent.toFixed(0)} %` +
    (o.effective_percent < o.percent - 0.5 ? ` (${o.effective_percent.toFixed(0)} % by the axis limits)` : "");
  $("override-value").textContent = text;
  $("override-box").classList.toggle("held", o.held);
  if (document.activeElement !== $("override")) $("override").value = String(o.percent);
}

function showReference(r) {
  if (!r || !r.phase) { $("reference-progress").textContent = ""; return; }
  const bands = r.latched.map((on, k) => `${k + 1}${on ? "✓" : "·"}`).join(" ");
  $("reference-progress").textContent = `referencing: ${r.phase} ${(100 * r.fraction).toFixed(0)} % · index ${bands}` +
    (r.message ? ` · ${r.message}` : "");
}

function showTeach(points) {
  const key = JSON.stringify(points);
  if ($("teach-list").dataset.key === key) return;
  $("teach-list").dataset.key = key;
  $("teach-list").innerHTML = "";
  for (const [name, pose] of Object.entries(points)) {
    const row = $("teach-list").insertRow();
    row.insertCell().textContent = name;
    row.insertCell().textContent = pose.map((v) => v.toFixed(3)).join(", ");
    const go = document.createElement("button");
    go.textContent = "Go to";
    go.dataset.teach = name;
    go.addEventListener("click", () => command("teach_goto", { name }));
    const del = document.createElement("button");
    del.textContent = "Delete";
    del.addEventListener("click", () => command("teach_delete", { name }));
    const cell = row.insertCell();
    cell.append(go, del);
  }
}

async function showTrigger(s) {
  const t = s.trigger;
  $("trig-state").textContent = t ? `${t.state}${t.fired_at_s !== null ? ` at ${t.fired_at_s.toFixed(3)} s` : ""}` : "off";
  $("trig-state").dataset.state = t ? t.state : "off";
  if (s.capture_id > captureShown) {
    captureShown = s.capture_id;
    const reply = await send("scope_capture");
    if (reply.ok) scope.showCapture(reply.result);
  }
}

function showProgram(p) {
  if (!p || !p.name) return;
  const steps = p.steps.map((s) => {
    const done = p.step !== null && (s.index < p.step || (!p.running && p.ok && s.index === p.step));
    const mark = done ? "✓" : (p.step === s.index && p.running ? `▶ ${(100 * p.fraction).toFixed(0)} %` :
      (p.step === s.index && !p.running ? "■ stopped" : ""));
    return `<div>${s.ok ? "" : "✗ "}${s.label} ${mark}${s.problems.length ? " — " + s.problems.join("; ") : ""}</div>`;
  });
  const state = p.running ? "running" : (p.ok === null ? "checked" : (p.ok ? "done" : `failed: ${p.message}`));
  $("program-progress").innerHTML = `<b>${p.name}</b>: ${state}` + steps.join("");
}

// ----- controls ---------------------------------------------------------------------------------
// The step and speed are positive; the sign is the button's.
function jogArgs(axis, direction) {
  const mode = $("jog-mode").value;
  return { axis, mode, step: Number($("jog-step").value), direction, speed: Number($("jog-speed").value),
           frame: $("jog-frame").value };
}

function stopJogHold() {
  if (jogTimer !== null) {
    clearInterval(jogTimer);
    jogTimer = null;
    send("jog_stop");
  }
}

function buildJog() {
  const box = $("jog-buttons");
  for (const sign of [1, -1]) {
    for (const axis of AXES) {
      const button = document.createElement("button");
      button.id = `jog-${axis}-${sign > 0 ? "plus" : "minus"}`;
      button.textContent = `${sign > 0 ? "+" : "−"}${axis.toUpperCase()}`;
      button.addEventListener("click", () => {
        if ($("jog-mode").value === "step") command("jog", jogArgs(axis, sign));
      });
      button.addEventListener("pointerdown", async () => {
        if ($("jog-mode").value !== "continuous") return;
        const reply = await command("jog", jogArgs(axis, sign));
        if (reply.ok) jogTimer = setInterval(() => send("jog_hold"), JOG_HOLD_MS);
      });
      for (const ev of ["pointerup", "pointerleave", "pointercancel"]) button.addEventListener(ev, stopJogHold);
      box.appendChild(button);
    }
  }
  window.addEventListener("blur", stopJogHold);
}

function moveArgs() {
  const pose = AXES.map((a) => Number($(`move-${a}`).value));
  return { pose_mm_deg: pose, frame: $("move-frame").value };
}

function buildMove() {
  const box = $("move-inputs");
  AXES.forEach((a, k) => {
    const label = document.createElement("label");
    label.textContent = `${a} ${k < 3 ? "mm" : "°"}`;
    const input = document.createElement("input");
    input.id = `move-${a}`;
    input.type = "number";
    input.step = "any";
    input.value = "0";
    input.addEventListener("input", schedulePreview);
    label.appendChild(input);
    box.appendChild(label);
  });
  $("move-frame").addEventListener("change", schedulePreview);
  $("btn-move").addEventListener("click", () => command("move_to", moveArgs()));
}

function schedulePreview() {
  clearTimeout(previewTimer);
  $("btn-move").disabled = true;
  previewTimer = setTimeout(async () => {
    const reply = await send("preview", moveArgs());
    const box = $("preview");
    if (!reply.ok) { box.className = "preview bad"; box.textContent = reply.reason; return; }
    const r = reply.result;
    box.className = r.ok ? "preview ok" : "preview bad";
    box.textContent = r.ok ? "reachable: the move may be sent" : `refused: ${r.reasons.join("; ")}`;
    $("btn-move").disabled = !r.ok;
  }, 200);
}

function buildScope() {
  scope = new ScopePlot($("scope-plot"), $("scope-legend"), $("scope-cursors"));
  $("scope-channels").addEventListener("input", () => { scopeFieldEdited = true; });
  $("btn-scope").addEventListener("click", () => {
    const channels = $("scope-channels").value.split(",").map((s) => s.trim()).filter(Boolean);
    scopeFieldEdited = false;
    command("scope", { channels });
  });
  $("btn-pause").addEventListener("click", () => {
    scope.paused = !scope.paused;
    $("btn-pause").textContent = scope.paused ? "Resume" : "Pause";
  });
  $("btn-record").addEventListener("click", async () => {
    const recording = lastFrame && lastFrame.scope.recording;
    const reply = await command(recording ? "record_stop" : "record_start");
    if (reply.ok && reply.result && reply.result.path) log(`recording: ${reply.result.path}`);
  });
}

function buildProgram() {
  $("program-file").addEventListener("change", async (ev) => {
    const file = ev.target.files[0];
    if (file) $("program-text").value = await file.text();
  });
  const args = () => ({ text: $("program-text").value, name: ($("program-file").files[0] || {}).name || "program.toml" });
  $("btn-dry").addEventListener("click", async () => {
    const reply = await command("program_check", args());
    if (reply.ok) showProgram({ ...reply.result, running: false, step: null, fraction: 0, ok: null });
  });
  $("btn-run").addEventListener("click", () => command("program_run", args()));
  $("btn-stop-program").addEventListener("click", () => command("program_stop"));
}

function buildTerminal() {
  const out = $("terminal-out");
  const show = (text, cls) => {
    const line = document.createElement("div");
    line.textContent = text;
    line.className = cls;
    out.appendChild(line);
    out.scrollTop = out.scrollHeight;
  };
  const print = (text, cls) => {
    show(text, cls);
    transcript.push([text, cls]);
    keep(TRANSCRIPT_KEY, transcript, 200);
  };
  for (const [text, cls] of transcript.slice(-200)) show(text, cls);
  $("terminal-line").addEventListener("keydown", async (ev) => {
    const input = $("terminal-line");
    if (ev.key === "ArrowUp" || ev.key === "ArrowDown") {
      historyAt = Math.max(0, Math.min(terminalHistory.length, historyAt + (ev.key === "ArrowUp" ? -1 : 1)));
      input.value = terminalHistory[historyAt] || "";
      ev.preventDefault();
      return;
    }
    if (ev.key !== "Enter" || !input.value.trim()) return;
    const line = input.value.trim();
    terminalHistory.push(line);
    keep(HISTORY_KEY, terminalHistory, 100);
    historyAt = terminalHistory.length;
    input.value = "";
    print(`> ${line}`, "cmd");
    const reply = await send("terminal", { line });
    if (reply.ok) print(reply.result.reply === "" ? "(ok)" : reply.result.reply, "reply");
    else print(reply.reason, "err");
  });
}

let buffers = [];

async function refreshBuffers(keepText = false) {
  const reply = await send("buffer_list");
  if (!reply.ok) return;
  buffers = reply.result;
  const select = $("buffer-select");
  const chosen = select.value === "" ? 0 : Number(select.value);
  select.innerHTML = buffers.map((b) => `<option value="${b.buffer}">buffer ${b.buffer}</option>`).join("");
  select.value = String(chosen);
  $("buffer-states").innerHTML = buffers.map((b) =>
    `<span class="${b.running ? "running" : (b.error ? "error" : "")}" data-buffer="${b.buffer}">` +
    `${b.buffer}: ${b.running ? "running" : (b.text.trim() ? "stopped" : "empty")} line ${b.line}` +
    `${b.error ? " — " + b.error : ""}</span>`).join("");
  if (!keepText) $("buffer-text").value = buffers[chosen] ? buffers[chosen].text : "";
}

function buildBuffers() {
  const chosen = () => Number($("buffer-select").value || 0);
  $("buffer-select").addEventListener("change", () => refreshBuffers());
  $("btn-buffer-refresh").addEventListener("click", () => refreshBuffers());
  $("btn-buffer-compile").addEventListener("click", async () => {
    const reply = await command("buffer_load", { buffer: chosen(), text: $("buffer-text").value });
    const box = $("buffer-error");
    if (reply.ok) box.textContent = "compiled";
    else if (reply.result && reply.result.line) {
      box.textContent = `line ${reply.result.line}, column ${reply.result.column}: ?${reply.result.code} ${reply.result.text}`;
      const lines = $("buffer-text").value.split("\n");
      const at = lines.slice(0, reply.result.line - 1).reduce((n, l) => n + l.length + 1, 0) + reply.result.column - 1;
      $("buffer-text").focus();
      $("buffer-text").setSelectionRange(at, at + 1);
    } else box.textContent = reply.reason;
    refreshBuffers(true);
  });
  $("btn-buffer-start").addEventListener("click", async () => { await command("buffer_start", { buffer: chosen() }); refreshBuffers(true); });
  $("btn-buffer-stop").addEventListener("click", async () => { await command("buffer_stop", { buffer: chosen() }); refreshBuffers(true); });
}

function buildPanels() {
  $("override").addEventListener("change", () => command("override", { percent: Number($("override").value) }));
  $("btn-reference").addEventListener("click", () => command("reference"));
  $("btn-frames").addEventListener("click", () => command("set_frames", {
    pivot_mm: ["x", "y", "z"].map((a) => Number($(`pivot-${a}`).value)),
    work_mm_deg: AXES.map((a) => Number($(`work-${a}`).value)) }));
  $("btn-teach").addEventListener("click", () => command("teach_store", { name: $("teach-name").value.trim() }));
  $("btn-teach-export").addEventListener("click", async () => {
    const reply = await command("teach_export", { program: "taught points" });
    if (!reply.ok) return;
    const url = URL.createObjectURL(new Blob([reply.result.toml], { type: "application/toml" }));
    const a = document.createElement("a");
    a.href = url;
    a.download = "taught-points.toml";
    a.click();
    URL.revokeObjectURL(url);
  });
  $("btn-arm").addEventListener("click", () => command("scope_trigger", {
    channel: $("trig-channel").value.trim(), level: Number($("trig-level").value), edge: $("trig-edge").value,
    pre_s: Number($("trig-pre").value), post_s: Number($("trig-post").value) }));
  $("btn-live").addEventListener("click", () => scope.live());
  $("events-faults").addEventListener("change", () => {
    for (const line of $("log").children) line.hidden = $("events-faults").checked && !["fault", "clear"].includes(line.dataset.kind);
  });
}

function bindButtons() {
  const simple = { "btn-enable": "enable", "btn-disable": "disable", "btn-home": "home", "btn-halt": "halt",
                   "btn-clear": "clear_faults" };
  for (const [id, cmd] of Object.entries(simple)) $(id).addEventListener("click", () => command(cmd));
  // E-stop acts on pointerdown (not click) so the command leaves as soon as the button is pressed.
  $("btn-estop").addEventListener("pointerdown", () => { stopJogHold(); command("estop"); });
  $("btn-estop").addEventListener("keydown", (ev) => { if (ev.key === " " || ev.key === "Enter") command("estop"); });
  document.addEventListener("keydown", (ev) => { if (ev.key === "Escape") { stopJogHold(); command("estop"); } });
}

bindButtons();
buildJog();
buildMove();
buildScope();
buildProgram();
buildTerminal();
buildBuffers();
buildPanels();
connect();
