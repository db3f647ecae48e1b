// A recorded trial: its record, events and configuration, and the paths seen from above.
import { api, el } from "../api.js";
import { flash, live } from "./shell.js";

const root = document.getElementById("trial");
const trialId = Number(root.dataset.trialId);
const svgNS = "http://www.w3.org/2000/svg";

function svg(tag, attrs) {
  const node = document.createElementNS(svgNS, tag);
  for (const [key, value] of Object.entries(attrs)) node.setAttribute(key, String(value));
  return node;
}

// Consecutive events of one kind (a command clamped at every tick) read as one line with their count.
function eventRuns(events) {
  const runs = [];
  for (const event of events) {
    const last = runs[runs.length - 1];
    if (last && last.kind === event.kind) {
      last.to = event.t;
      last.count += 1;
    } else {
      runs.push({ kind: event.kind, from: event.t, to: event.t, count: 1 });
    }
  }
  return runs;
}

async function load() {
  const trial = await api("GET", `/api/trials/${trialId}`);
  document.getElementById("back").href = `/console/participants/${trial.participant_id}`;
  document.getElementById("back").textContent = `← ${trial.participant_code}`;
  document.getElementById("t-title").textContent =
    `${trial.is_practice ? "practice" : trial.index}${trial.condition ? ` · ${trial.condition}` : ""} (attempt ${trial.attempt})`;
  document.getElementById("t-status").textContent = trial.status;
  document.getElementById("t-line").textContent = [
    trial.started_at ? `started ${new Date(trial.started_at).toLocaleString()}` : "not started",
    `${trial.frames} frames, ${trial.events} events`,
    trial.last_t !== null ? `recorded up to t = ${trial.last_t.toFixed(1)} s` : "",
    trial.status_reason || "",
  ].filter(Boolean).join(" · ");
  document.getElementById("config").textContent = JSON.stringify(trial.controller_config, null, 2);

  const events = await api("GET", `/api/trials/${trialId}/events`);
  document.getElementById("events").replaceChildren(...eventRuns(events.data
    .filter((event) => event.kind !== "trial_config"))
    .map((run) => el("li", { "data-count": run.count }, run.count === 1 ? `${run.from.toFixed(2)} s  ${run.kind}`
      : `${run.from.toFixed(2)}–${run.to.toFixed(2)} s  ${run.kind} ×${run.count}`)));
  const config = events.data.find((event) => event.kind === "trial_config");
  if (config) document.getElementById("config").textContent = JSON.stringify(config.payload, null, 2);

  const paths = await api("GET", `/api/trials/${trialId}/trajectory?max_points=1500`);
  const plot = document.getElementById("paths");
  const group = svg("g", { transform: "scale(1,-1)" });
  group.append(svg("rect", { x: -1, y: -2.9, width: 2, height: 5.8, fill: "none", stroke: "#777", "stroke-width": 0.02 }));
  for (const [agent, samples] of Object.entries(paths.agents)) {
    const points = samples.map(([, x, y]) => `${x.toFixed(3)},${y.toFixed(3)}`).join(" ");
    group.append(svg("polyline", {
      points, fill: "none", "stroke-width": 0.025, "data-agent": agent,
      stroke: agent === "robot" ? "#1f5fbf" : "#e07b00", opacity: 0.8,
    }));
  }
  plot.replaceChildren(group);
}

const fixed = (value, digits = 2) => (value === null || value === undefined ? "–" : Number(value).toFixed(digits));
const LABELS = { n_encounters: "encounters", min_separation_overall_m: "minimum separation (m)",
  human_aa_m_s2: "human AA (m/s²)", robot_aa_m_s2: "robot AA (m/s²)", human_mean_speed_m_s: "human mean speed (m/s)" };

async function loadSummary() {
  const summary = await api("GET", `/api/trials/${trialId}/summary`);
  document.getElementById("m-note").hidden = !summary.measures_note;
  document.getElementById("m-note").textContent = summary.measures_note || "";
  document.querySelector("#m-trial tbody").replaceChildren(...Object.entries(summary.measures || {}).map(([name, value]) =>
    el("tr", {}, el("th", {}, LABELS[name] || name), el("td", {}, name.startsWith("n_") ? value : fixed(value)))));
  document.querySelector("#m-encounters tbody").replaceChildren(...summary.encounters.map((e) => el("tr", {},
    el("td", {}, e.encounter + 1), el("td", {}, e.passed ? "yes" : "no"), el("td", {}, fixed(e.min_separation_m)),
    el("td", {}, `${e.human_side ?? "–"} / ${e.robot_side ?? "–"}`), el("td", {}, fixed(e.conflict_resolution_time_s)),
    el("td", {}, fixed(e.robot_responsibility)), el("td", {}, fixed(e.human_pi_rad_m, 3)))));
  document.getElementById("m-encounters").hidden = summary.encounters.length === 0;
  const answers = Object.entries(summary.answers);
  document.getElementById("answers").replaceChildren(...(answers.length ? answers.map(([instrument, scores]) =>
    el("li", {}, `${instrument}: `, Object.entries(scores).map(([k, v]) => `${k} ${fixed(v)}`).join(", ")))
    : [el("li", { class: "muted" }, "none yet")]));
  document.getElementById("downloads").replaceChildren(...summary.downloads.map((link) =>
    el("li", {}, el("a", { href: link.href, download: true }, link.label))));
  return summary;
}

// The record and the summary load side by side: one failing (a busy server mid-trial) must not blank the other.
async function loadAll() {
  const failed = (await Promise.allSettled([load(), loadSummary()])).find((result) => result.status === "rejected");
  if (failed) throw failed.reason;
}

// Live: the status line follows the running trial; its end (and its answers arriving) reload the page's data.
live.on("frame", (frame) => {
  if (frame.trial_id !== trialId) return;
  document.getElementById("t-status").textContent = "running";
  document.getElementById("t-line").textContent = `running · t = ${frame.t.toFixed(1)} s`
    + (frame.debug ? ` · ${frame.debug.phase}, traversal ${frame.debug.traversal}` : "");
});
live.on("event", (message) => {
  if (message.trial_id === trialId && message.kind === "trial_end") setTimeout(() => loadAll().catch(() => null), 800);
});
live.on("state", () => { loadAll().catch(() => null); });
loadAll().catch((error) => flash(error.message));
