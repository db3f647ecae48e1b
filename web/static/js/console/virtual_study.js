// The study page's virtual-study panel: run this study's protocol with simulated participants (stored
// apart, labelled VIRTUAL), follow its phase and trials while it runs, and open its report when done.
import { api, el } from "../api.js";
import { flash } from "./shell.js";

const studyId = Number(document.getElementById("dashboard").dataset.studyId);
const url = `/api/studies/${studyId}/virtual-study`;
const form = document.getElementById("v-form");
const $ = (id) => document.getElementById(id);
const PHASES = {
  starting: "Starting the simulator",
  enrolling: "Enrolling simulated participants",
  simulating: "Simulating trials",
  recording: "Recording trials",
  report: "Writing the report",
  done: "Done",
  failed: "Failed",
};
let timer = null;
let filled = false;

const when = (iso) => (iso ? new Date(iso).toLocaleString([], { dateStyle: "short", timeStyle: "short" }) : "–");
const reportLinks = (run) => [
  el("a", { href: `/console/virtual-runs/${run}/report`, target: "_blank", rel: "noopener" }, "VIRTUAL report"),
  " · ",
  el("a", { href: `/console/virtual-runs/${run}/report.html` }, "download"),
];

// The form starts from this study's latest job (what is running shows what it runs), else the defaults.
function fill(panel) {
  const f = form.elements;
  const start = panel.job || panel.defaults;
  for (const name of ["participants", "traversals", "seed"]) {
    f[name].min = panel.limits[name][0];
    f[name].max = panel.limits[name][1];
    f[name].value = start[name] ?? "";
  }
  const describe = panel.response_model_descriptions || {};
  f.response_model.replaceChildren(...panel.response_models.map((m) => el("option", { value: m, title: describe[m] }, m)));
  f.response_model.value = start.response_model;
  filled = true;
}

function showJob(job) {
  $("v-job").hidden = !job;
  if (!job) return;
  const label = PHASES[job.phase] || job.phase;
  $("v-phase").textContent = `VIRTUAL · ${label}`;
  $("v-count").textContent = `${job.done} of ${job.total} trials · ${job.participants} simulated participants, `
    + `seed ${job.seed}, started ${when(job.started_at)} by ${job.actor}`;
  const bar = $("v-progress");
  bar.max = Math.max(job.total, 1);
  // Indeterminate until the first trial is in (starting the simulator's workers takes a while).
  if (["starting", "enrolling"].includes(job.phase) || (job.phase === "simulating" && !job.done)) {
    bar.removeAttribute("value");
  }
  else bar.value = job.phase === "done" ? bar.max : job.done;
  $("v-error").hidden = job.phase !== "failed";
  $("v-error").textContent = job.error || "";
  $("v-done").hidden = job.phase !== "done" || !job.run;
  $("v-done").replaceChildren(...(job.run ? ["Finished: ", ...reportLinks(job.run)] : []));
}

function render(panel) {
  if (!filled) fill(panel);
  $("v-reason").hidden = panel.supported;
  $("v-reason").textContent = panel.supported ? "" : `This study cannot be simulated: ${panel.reason}`;
  $("v-notes").replaceChildren(...panel.notes.map((note) => el("li", {}, note)));
  const running = panel.job?.running || !!panel.busy;
  for (const field of form.elements) field.disabled = !panel.supported || running;
  showJob(panel.job);
  $("v-busy").hidden = !panel.busy;
  $("v-busy").textContent = panel.busy
    ? `Another virtual study is running on this server (${panel.busy.study_name}: `
      + `${PHASES[panel.busy.phase] || panel.busy.phase}, ${panel.busy.done} of ${panel.busy.total} trials).`
    : "";
  $("v-runs").querySelector("tbody").replaceChildren(...(panel.runs.length ? panel.runs.map((run) => el("tr",
    { dataset: { run: run.run } },
    el("td", {}, when(run.finished_at)),
    el("td", {}, run.participants),
    el("td", {}, run.trials),
    el("td", {}, run.traversals ?? "–"),
    el("td", {}, run.seed ?? "–"),
    el("td", {}, `${run.response_model ?? "–"}${run.answers_stored ? ` (${run.answers_stored} answers)` : ""}`),
    el("td", {}, run.started_by ?? "–"),
    el("td", {}, ...reportLinks(run.run)))) : [el("tr", {}, el("td", { colspan: 8, class: "muted" }, "none yet"))]));
  return running;
}

async function refresh() {
  clearTimeout(timer);
  const panel = await api("GET", url);
  if (render(panel)) timer = setTimeout(poll, panel.job?.running ? 1000 : 5000);
}

function poll() {
  refresh().catch((error) => { flash(error.message); timer = setTimeout(poll, 5000); });
}

function problem(message, field) {
  $("v-problem").hidden = !message;
  $("v-problem").textContent = message || "";
  for (const input of form.elements) input.classList.toggle("has-problem", !!field && input.name === field);
}

form.addEventListener("submit", async (event) => {
  event.preventDefault();
  const f = form.elements;
  const number = (input) => (input.value.trim() === "" ? undefined : Number(input.value));
  const body = {
    participants: number(f.participants),
    traversals: number(f.traversals),
    seed: number(f.seed) ?? 0,
    response_model: f.response_model.value,
    figures: f.figures.checked,
  };
  problem(null);
  try {
    const job = await api("POST", url, body);
    showJob(job);
  } catch (error) {
    problem(error.message, error.detail?.field);
  }
  poll();
});

poll();
