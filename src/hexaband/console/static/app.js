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

function log(text, bad = false) {
  const line = document.createElement("div");
  line.textContent = `${new Date().toLocaleTimeString()} ${text}`;
  if (bad) line.className = "bad";
  $("log").prepend(line);
  while ($("log").childElementCount > 200) $("log").lastChild.remove();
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

async function command(cmd, args = {}) {
  const reply = await send(cmd, args);
  if (reply.ok) log(`${cmd}: ok`);
  else log(`${cmd} refused: ${reply.reason}`, true);
  return reply;
}

function connect() {
  const token = new URLSearchParams(location.search).get("token");
  const url = `ws://${location.host}/ws${token ? `?token=${encodeURIComponent(token)}` : ""}`;
  socket = new WebSocket(url);
  socket.onopen = () => { $("status").textContent = "connected"; $("status").className = "status on"; };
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
  });
  const rows = $("bands").tBodies[0].rows;
  [[f.band_length_mm, 3], [f.band_force_n, 2], [f.following_error_um, 2]].forEach(([values, d], r) => {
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
  $("record-state").textContent = f.scope.recording ? `recording to ${f.scope.recording}` : "";
  $("btn-record").textContent = f.scope.recording ? "Stop recording" : "Record";
  showProgram(f.program);
}

function showProgram(p) {
  if (!p || !p.name) return;
  const steps = p.steps.map((s) => {
    const mark = p.step === s.index ? `▶ ${(100 * p.fraction).toFixed(0)} %` : (p.step !== null && s.index < p.step ? "✓" : "");
    return `<div>${s.ok ? "" : "✗ "}${s.label} ${mark}${s.problems.length ? " — " + s.problems.join("; ") : ""}</div>`;
  });
  const state = p.running ? "running" : (p.ok === null ? "checked" : (p.ok ? "done" : `failed: ${p.message}`));
  $("program-progress").innerHTML = `<b>${p.name}</b>: ${state}` + steps.join("");
}

// ----- controls ---------------------------------------------------------------------------------
function jogArgs(axis, direction) {
  const mode = $("jog-mode").value;
  const step = Number($("jog-step").value) * direction;
  return { axis, mode, step, direction, speed: Number($("jog-speed").value) };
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
  scope = new ScopePlot($("scope-plot"));
  $("btn-scope").addEventListener("click", () => {
    const channels = $("scope-channels").value.split(",").map((s) => s.trim()).filter(Boolean);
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
connect();
