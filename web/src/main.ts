// Entry point: finds the page's parts, builds the app, and opens the first job: a share link's
// (`#job=...`), else the preset named in the URL (`?preset=fox`), else the autosaved session, else
// the default preset. `document.body.dataset.ready` becomes "true" once both sides are loaded and
// drawn ("error" if one failed); `dataset.transfer` follows the transfer: the e2e tests wait on both.
import { inBackground } from './background';
import { App, type SideDom, type ToolId, stemOf } from './app';
import { readZip, relativeNames } from './zip';
import { pruneFiles, saveFile, saveHistory, saveJob, savedFiles, savedHistory, savedJob } from './autosave';
import { assignDrop, filesNeeded, type Slot } from './files';
import type { Command } from './job/commands';
import { type GarmentRef, type Job, JobFormatError, emptyJob, parseJob, rebaseJob, serialiseJob } from './job/job';
import { BUILTIN_TEXTURES, PRESETS, type Preset, presetById, resolveUri } from './presets';
import { type FileHashes, decodeShareHash, sha256Hex, shareUrl } from './share';
import { SolverClient, oversizeMessage } from './solver/client';
import { AppState, SIDES, type SideId } from './state';
import { LOOP_NAMES } from './tools/loop-tool';
import { ErrorList } from './ui/errors';
import { type PanelDom, renderLoops, renderMarkers, renderSlots, renderSuggest, renderTransfer } from './ui/panels';
import { progressSummary } from './ui/progress';
import { mountAnnotationsChoice } from './ui/annotations-choice';
import { mountBackendSetting } from './ui/backend';
import { mountFirstSteps } from './ui/first-steps';
import { mountPatternView } from './ui/pattern-view';
import { type Shortcut, installShortcuts, keys, renderHelp, shortcut } from './ui/shortcuts';
import { Viewport } from './viewport/viewport';

performance.mark('app:script'); // the startup benchmark (scripts/bench-startup.mjs) reads these marks

function element<T extends HTMLElement>(selector: string): T {
  const found = document.querySelector<T>(selector);
  if (!found) throw new Error(`the page has no ${selector}`);
  return found;
}

const sides = {} as Record<SideId, SideDom>;
const viewports = {} as Record<SideId, Viewport>;
for (const side of SIDES) {
  const section = element<HTMLElement>(`#side-${side}`);
  sides[side] = { section, figures: element<HTMLElement>(`#side-${side} .figures`) };
  viewports[side] = new Viewport(element<HTMLElement>(`#side-${side} .viewport`));
}

const baseUri = document.baseURI;
const state = new AppState();
const errors = new ErrorList(element('#errors'));
const solver = new SolverClient();
const defaultPreset = presetById(null);
const app = new App(
  { state, solver, viewports, sides, errors, baseUri },
  emptyJob(defaultPreset.source.body, defaultPreset.source.garments, defaultPreset.target.body),
);
const status = element<HTMLElement>('#status');
const panel: PanelDom = {
  slots: element('#slots'),
  markerList: element('#marker-list'),
  markerCount: element('#marker-count'),
  loopBody: element('#loop-list tbody'),
  suggest: element('#suggest'),
  suggestNote: element('#suggest-note'),
  suggestCheck: element('#suggest-check'),
  stages: element('#stages'),
  report: element('#report'),
};

// ---- opening jobs ---------------------------------------------------------------------------

async function presetJob(preset: Preset): Promise<Job> {
  const { source, target } = preset;
  if (!preset.job) return emptyJob(source.body, source.garments, target.body);
  const url = resolveUri(preset.job, baseUri);
  const response = await fetch(url);
  if (!response.ok) throw new JobFormatError(`${preset.job}: HTTP ${response.status}`);
  return rebaseJob(parseJob(await response.text(), preset.job), url, baseUri, BUILTIN_TEXTURES);
}

/** Opens `job` and waits until both sides are drawn; then the page is ready. */
async function show(job: Job, label: string): Promise<void> {
  document.body.dataset.ready = 'false';
  status.textContent = `Loading ${label}…`;
  const started = performance.now();
  await app.open(job);
  await settle(started);
}

/** The dropped files a share link named, by name and SHA-256: a file dropped for one must match. */
let linkedHashes: FileHashes = {};

async function settle(started: number): Promise<void> {
  await app.loadMeshes();
  if (!state.ready) {
    const missing = app.missingLocalFiles();
    if (missing.length > 0) {
      const checked = missing.filter((name) => linkedHashes[name]);
      const note = checked.length > 0 ? ` The link checks their content (SHA-256): ${checked.map((name) => `${name} ${(linkedHashes[name] as string).slice(0, 12)}…`).join(', ')}.` : '';
      errors.show(new Error(`This job names files from the computer it was made on: ${missing.join(', ')}. Drop them on the page to load them.${note}`));
    }
    status.textContent = 'Loading failed';
    document.body.dataset.ready = 'error';
    return;
  }
  await Promise.all(SIDES.map((side) => viewports[side].nextFrame()));
  status.textContent = `Loaded in ${Math.round(performance.now() - started)} ms`;
  if (performance.getEntriesByName('app:ready').length === 0) performance.mark('app:ready');
  document.body.dataset.ready = 'true';
  app.warmUpTransfer();
}

const select = element<HTMLSelectElement>('#preset-select');
for (const preset of PRESETS) select.add(new Option(preset.label, preset.id));
// Shown while the job is not a preset's (a link, a saved session, dropped files).
const customOption = new Option('your job', '');
customOption.disabled = true;
select.add(customOption);

async function openPreset(preset: Preset): Promise<void> {
  select.value = preset.id;
  // Not ready from the moment it is picked: the job file is fetched before show() starts.
  document.body.dataset.ready = 'false';
  status.textContent = `Loading ${preset.label}…`;
  try {
    await show(await presetJob(preset), preset.label);
  } catch (error) {
    errors.show(error);
    document.body.dataset.ready = 'error';
  }
}

select.addEventListener('change', () => {
  const url = new URL(location.href);
  url.searchParams.set('preset', select.value);
  url.hash = '';
  history.replaceState(null, '', url);
  void openPreset(presetById(select.value));
});

async function start(): Promise<void> {
  const params = new URLSearchParams(location.search);
  let linked: Job | null = null;
  try {
    const shared = decodeShareHash(location.hash);
    linked = shared?.job ?? null;
    linkedHashes = shared?.files ?? {};
  } catch (error) {
    errors.show(error);
  }
  if (linked) {
    select.value = '';
    await show(linked, 'the linked job');
    // A link restores the state and recomputes the result.
    if (state.ready) void app.transfer();
    return;
  }
  if (!params.has('preset')) {
    const saved = savedJob();
    if (saved) {
      try {
        for (const [name, bytes] of await savedFiles()) app.files.set(name, bytes);
      } catch {
        // no IndexedDB (private mode): files dropped earlier are asked for again by the load errors
      }
      select.value = '';
      // read before the job opens: opening starts a fresh history, which the autosave then writes
      const steps = savedHistory();
      await show(saved, 'the saved session');
      // the undo history too (issue 20), where it is this job's
      if (steps && !app.history.adoptSteps(steps)) console.warn('garment-transfer: the saved undo history does not match the saved job; it starts empty');
      return;
    }
  }
  await openPreset(presetById(params.get('preset')));
}

// ---- autosave, and the URL once the job is edited ---------------------------------------------

/**
 * Files stored for the autosave in this page that no job has named yet (a texture dropped ahead of
 * its mesh): kept until one does. Every other stored file the job does not need is pruned at the
 * next save (issue 20).
 */
const pendingFiles = new Set<string>();

function storeFile(name: string, bytes: Uint8Array): void {
  pendingFiles.add(name);
  inBackground(saveFile(name, bytes), `storing ${name} for the autosave`);
}

/** Deletes the stored files the job no longer needs (and that are not waiting to be named). */
function pruneStoredFiles(): void {
  const needed = filesNeeded(app.localFilesNamed(), (name) => app.files.get(name));
  for (const name of needed) pendingFiles.delete(name);
  inBackground(pruneFiles(new Set([...needed, ...pendingFiles])), 'pruning the stored files');
}

let saveTimer = 0;
app.history.subscribe((job, command) => {
  if (command !== null && (command.type === 'mesh.set' || command.type === 'garments.set' || command.type === 'batch' || command.type === 'job.replace')) {
    select.value = '';
  }
  if (command !== null && (location.search || location.hash)) {
    // The URL named a preset or a link; once edited it names neither, so a reload restores the session.
    history.replaceState(null, '', location.pathname);
  }
  clearTimeout(saveTimer);
  saveTimer = window.setTimeout(() => {
    try {
      saveJob(job);
      saveHistory(app.history.steps());
      pruneStoredFiles();
    } catch (error) {
      errors.show(new Error(`The session could not be saved: ${String(error)}`));
    }
  }, 200);
});

// ---- files: open, drop, import ---------------------------------------------------------------

/**
 * The files in `dropped` with each .zip replaced by its files (issue 20), named relative to the
 * shallowest folder in it that holds a mesh (`relativeNames`); a zip that cannot be read is said and
 * left out, the other files still come.
 */
async function withArchivesOpened(dropped: File[]): Promise<File[]> {
  const out: File[] = [];
  for (const file of dropped) {
    if (!/\.zip$/i.test(file.name) || oversizeMessage(file.name, file.size) !== null) {
      out.push(file);
      continue;
    }
    try {
      const entries = await readZip(new Uint8Array(await file.arrayBuffer()), file.name);
      const names = relativeNames(entries.map((entry) => entry.path));
      if (entries.length === 0) errors.show(new Error(`${file.name}: the archive holds no file`));
      for (const [k, entry] of entries.entries()) out.push(new File([entry.bytes as BlobPart], names[k] as string));
    } catch (error) {
      errors.show(error);
    }
  }
  return out;
}

async function takeFiles(given: File[], droppedOn: 'source' | 'target' | null): Promise<void> {
  // A file over the size limit is refused on its size, before it is read (issue 8).
  for (const file of given) {
    const tooBig = oversizeMessage(file.name, file.size);
    if (tooBig) errors.show(new Error(`Cannot load ${tooBig}`));
  }
  const dropped = await withArchivesOpened(given.filter((file) => oversizeMessage(file.name, file.size) === null));
  for (const file of dropped) {
    const tooBig = oversizeMessage(file.name, file.size);
    if (tooBig) errors.show(new Error(`Cannot load ${tooBig}`));
  }
  const files = dropped.filter((file) => oversizeMessage(file.name, file.size) === null);
  const plan = assignDrop(
    files.map((file) => file.name),
    droppedOn,
  );
  for (const name of plan.unknown) {
    errors.show(new Error(`Cannot use ${name}: not a mesh (.obj, .glb, .gltf), a side file (.bin, .mtl, an image) or a job (.job.json)`));
  }
  const bytesOf = new Map<string, Uint8Array>();
  await Promise.all(files.map(async (file) => bytesOf.set(file.name, new Uint8Array(await file.arrayBuffer()))));
  // Files the job already names (a link or a saved session asked for them) fill their places; a
  // link names them by content too, so a different file of the same name is refused.
  const missing = new Set(app.missingLocalFiles());
  const refusals: Error[] = [];
  for (const name of [...bytesOf.keys()].filter((n) => missing.has(n))) {
    const expected = linkedHashes[name];
    if (!expected) continue;
    let actual: string;
    try {
      actual = await sha256Hex(bytesOf.get(name) as Uint8Array);
    } catch {
      continue; // no WebCrypto here: the name has to do
    }
    if (actual !== expected) {
      missing.delete(name);
      bytesOf.delete(name);
      refusals.push(new Error(`Cannot use ${name}: it is not the file the link names (its SHA-256 is ${actual.slice(0, 12)}…, the link's ${expected.slice(0, 12)}…). Drop the original ${name}.`));
    }
  }
  plan.meshes = plan.meshes.filter((mesh) => bytesOf.has(mesh.name));
  plan.sideFiles = plan.sideFiles.filter((name) => bytesOf.has(name));
  for (const name of plan.sideFiles) {
    app.files.set(name, bytesOf.get(name) as Uint8Array);
    storeFile(name, bytesOf.get(name) as Uint8Array);
  }
  for (const name of plan.jobs) {
    let job: Job;
    try {
      job = parseJob(new TextDecoder().decode(bytesOf.get(name)), name);
    } catch (error) {
      errors.show(error);
      continue;
    }
    const started = performance.now();
    document.body.dataset.ready = 'false';
    status.textContent = `Opening ${name}…`;
    app.execute({ type: 'job.replace', from: app.job, to: job });
    await settle(started);
  }
  const asked = [...bytesOf.keys()].filter((name) => missing.has(name));
  if (asked.length > 0) {
    for (const name of asked) {
      app.files.set(name, bytesOf.get(name) as Uint8Array);
      storeFile(name, bytesOf.get(name) as Uint8Array);
    }
    plan.meshes = plan.meshes.filter((mesh) => !asked.includes(mesh.name));
    const started = performance.now();
    document.body.dataset.ready = 'false';
    errors.clear();
    await app.reloadFiles(asked);
    await settle(started);
  }
  for (const refusal of refusals) errors.show(refusal);
  const commands: Command[] = [];
  const garments: GarmentRef[] = [];
  const refused: string[] = [...plan.unknown];
  if (plan.meshes.length > 0) status.textContent = `Reading ${plan.meshes.map((mesh) => mesh.name).join(', ')}…`;
  for (const { name, slot } of plan.meshes) {
    const bytes = bytesOf.get(name) as Uint8Array;
    // Checked by the solver before it goes into the job: a broken file is named in an error and the
    // job keeps what it had.
    try {
      const loaded = await solver.loadMesh(name, bytes.slice(), app.files.othersThan(name));
      inBackground(solver.freeMesh(loaded.id), 'freeing a mesh in the solver');
    } catch (error) {
      errors.show(error);
      refused.push(name);
      continue;
    }
    app.files.set(name, bytes);
    storeFile(name, bytes);
    if (slot === 'garments') garments.push({ uri: name, texture: 'checker' });
    else commands.push(meshCommand(slot, name));
  }
  if (garments.length > 0) commands.push({ type: 'garments.set', from: app.job.garments, to: garments });
  if (commands.length > 0) {
    const started = performance.now();
    document.body.dataset.ready = 'false';
    const before = app.job;
    app.execute(commands.length === 1 ? (commands[0] as Command) : { type: 'batch', label: 'open files', commands });
    await settle(started);
    offerAnnotationsChoice(before, commands);
  } else if (refused.length > 0) {
    // What was loaded is still there: say so, not "Nothing loaded" (issue 23).
    status.textContent = `Not loaded: ${refused.join(', ')} (see the error); the job is as it was`;
  }
}

// ---- markers and loops after a new body (issue 23): keep them or clear them, never silently ------

const offerAnnotationsChoice = mountAnnotationsChoice(
  {
    box: element('#annotations-choice'),
    text: element('#annotations-choice-text'),
    keep: element('#annotations-keep'),
    clear: element('#annotations-clear-new'),
    suggest: element('#annotations-suggest'),
    clearAll: element('#annotations-clear'),
  },
  app,
);

function meshCommand(slot: Exclude<Slot, 'garments'>, uri: string): Command {
  return { type: 'mesh.set', slot, from: app.job[slot], to: { uri } };
}

const dropOverlay = element<HTMLElement>('#drop-overlay');
let dragDepth = 0;
window.addEventListener('dragenter', (event) => {
  if (!event.dataTransfer?.types.includes('Files')) return;
  dragDepth++;
  dropOverlay.hidden = false;
});
window.addEventListener('dragleave', () => {
  dragDepth = Math.max(0, dragDepth - 1);
  if (dragDepth === 0) dropOverlay.hidden = true;
});
window.addEventListener('dragover', (event) => {
  event.preventDefault();
  if (event.dataTransfer) event.dataTransfer.dropEffect = 'copy';
  for (const target of dropOverlay.querySelectorAll<HTMLElement>('[data-drop]')) {
    target.classList.toggle('over', target.contains(event.target as Node));
  }
});
window.addEventListener('drop', (event) => {
  event.preventDefault();
  dragDepth = 0;
  dropOverlay.hidden = true;
  // a dropped folder's entries must be taken while the event lasts; its files are read after
  const entries = [...(event.dataTransfer?.items ?? [])].map((item) => item.webkitGetAsEntry?.() ?? null);
  const files = [...(event.dataTransfer?.files ?? [])];
  if (files.length === 0) return;
  const at = event.target instanceof Element ? event.target : null;
  const side = (at?.closest<HTMLElement>('[data-drop]')?.dataset.drop ?? at?.closest<HTMLElement>('.side')?.dataset.side ?? null) as
    | SideId
    | null;
  if (!entries.some((entry) => entry?.isDirectory)) {
    void takeFiles(files, side);
    return;
  }
  void filesOfFolders(entries).then(
    (found) => takeFiles(found, side),
    (error: unknown) => errors.show(error),
  );
});

/**
 * The files under the dropped entries (folders walked), named relative to the shallowest folder that
 * holds a mesh (`relativeNames`), as a zip's are.
 */
async function filesOfFolders(entries: (FileSystemEntry | null)[]): Promise<File[]> {
  const found: { path: string; file: File }[] = [];
  const walk = async (entry: FileSystemEntry): Promise<void> => {
    if (entry.isFile) {
      const file = await new Promise<File>((resolve, reject) => (entry as FileSystemFileEntry).file(resolve, reject));
      found.push({ path: entry.fullPath.replace(/^\//, ''), file });
      return;
    }
    const reader = (entry as FileSystemDirectoryEntry).createReader();
    for (;;) {
      const batch = await new Promise<FileSystemEntry[]>((resolve, reject) => reader.readEntries(resolve, reject));
      if (batch.length === 0) break;
      for (const child of batch) await walk(child);
    }
  };
  for (const entry of entries) if (entry) await walk(entry);
  const names = relativeNames(found.map((f) => f.path));
  return found.map(({ file }, k) => new File([file], names[k] as string));
}

const openInput = element<HTMLInputElement>('#open-files');
openInput.addEventListener('change', () => {
  const files = [...(openInput.files ?? [])];
  openInput.value = '';
  void takeFiles(files, null);
});

// ---- export and share ------------------------------------------------------------------------

const exportJob = element<HTMLAnchorElement>('#export-job');
const exportResult = element<HTMLAnchorElement>('#export-result');
const exportReport = element<HTMLAnchorElement>('#export-report');
const exportBody = element<HTMLAnchorElement>('#export-body');
const withBody = element<HTMLInputElement>('#export-with-body');
withBody.addEventListener('change', () => refreshDownloads());
let jobUrl = '';
let resultUrl = '';
let linkedResult: unknown = null;
/** The report and deformed-body downloads, made for the result (and report) they were made of. */
const sideDownloads = { report: '', body: '', reportOf: null as unknown, bodyOf: null as unknown };

let linkedJob: Job | null = null;

function refreshDownloads(): void {
  if (linkedJob !== app.job) {
    linkedJob = app.job;
    if (jobUrl) URL.revokeObjectURL(jobUrl);
    jobUrl = URL.createObjectURL(new Blob([serialiseJob(app.job)], { type: 'application/json' }));
    exportJob.href = jobUrl;
  }
  const result = app.resultOnScreen;
  refreshSideDownloads(result);
  const bytes = result ? (withBody.checked ? app.lastResultWithBody : result.glb) : null;
  if (bytes === linkedResult) return;
  linkedResult = bytes;
  if (resultUrl) URL.revokeObjectURL(resultUrl);
  resultUrl = bytes ? URL.createObjectURL(new Blob([bytes as BlobPart], { type: 'model/gltf-binary' })) : '';
  exportResult.download = withBody.checked ? 'transferred-with-body.glb' : 'transferred.glb';
  if (resultUrl) exportResult.href = resultUrl;
  else exportResult.removeAttribute('href');
  exportResult.setAttribute('aria-disabled', String(!bytes));
}

/** Report ↓ and Body ↓ (issue 20): the result on screen's report and deformed source body, or disabled. */
function refreshSideDownloads(result: typeof app.resultOnScreen): void {
  const link = (anchor: HTMLAnchorElement, url: string) => {
    if (url) anchor.href = url;
    else anchor.removeAttribute('href');
    anchor.setAttribute('aria-disabled', String(!url));
  };
  // a brush stroke's re-solve replaces the report (its texture figures), not the body
  const report = result?.report ?? null;
  if (report !== sideDownloads.reportOf) {
    if (sideDownloads.report) URL.revokeObjectURL(sideDownloads.report);
    sideDownloads.report = report ? URL.createObjectURL(new Blob([JSON.stringify(report, null, 2)], { type: 'application/json' })) : '';
    sideDownloads.reportOf = report;
    link(exportReport, sideDownloads.report);
  }
  const body = result && result.deformedBodyGlb.length > 0 ? result.deformedBodyGlb : null;
  if (body !== sideDownloads.bodyOf) {
    if (sideDownloads.body) URL.revokeObjectURL(sideDownloads.body);
    sideDownloads.body = body ? URL.createObjectURL(new Blob([body as BlobPart], { type: 'model/gltf-binary' })) : '';
    sideDownloads.bodyOf = body;
    link(exportBody, sideDownloads.body);
  }
}

mountPatternView(element('#pattern-open'), element('#pattern-view'), app, solver);

const shareBox = element<HTMLElement>('#share-box');
const shareLink = element<HTMLInputElement>('#share-link');
/** SHA-256 of each dropped file the job names (none where the page has no WebCrypto). */
async function localFileHashes(): Promise<FileHashes> {
  const hashes: FileHashes = {};
  for (const name of app.localFilesNamed()) {
    const bytes = app.files.get(name);
    if (!bytes) continue;
    try {
      hashes[name] = await sha256Hex(bytes);
    } catch {
      return {};
    }
  }
  return hashes;
}

async function share(): Promise<void> {
  const url = shareUrl(location.href, app.job, await localFileHashes());
  shareLink.value = url;
  shareBox.hidden = false;
  shareLink.select();
  void navigator.clipboard?.writeText(url).then(
    () => (status.textContent = 'Link copied'),
    () => {},
  );
}
element('#share').addEventListener('click', () => void share());
element('#share-close').addEventListener('click', () => (shareBox.hidden = true));

// ---- toolbar ---------------------------------------------------------------------------------

const toolButtons = [...document.querySelectorAll<HTMLButtonElement>('button[data-tool]')];
for (const button of toolButtons) button.addEventListener('click', () => app.setTool(button.dataset.tool as ToolId));
const undoButton = element<HTMLButtonElement>('#undo');
const redoButton = element<HTMLButtonElement>('#redo');
undoButton.addEventListener('click', () => app.undo());
redoButton.addEventListener('click', () => app.redo());
const transferButton = element<HTMLButtonElement>('#transfer');
const cancelButton = element<HTMLButtonElement>('#cancel');
transferButton.addEventListener('click', () => void app.transfer());
cancelButton.addEventListener('click', () => app.cancelTransfer());

panel.suggest.addEventListener('click', () => void app.suggestions.suggest());

const loopName = element<HTMLInputElement>('#loop-name');
const loopNames = element<HTMLDataListElement>('#loop-names');
for (const name of LOOP_NAMES) loopNames.append(new Option(name, name));
loopName.addEventListener('input', () => (app.loopTool.nextName = loopName.value.trim() || 'loop'));
element('#loop-finish').addEventListener('click', () => {
  app.setTool('loop');
  app.loopTool.finish();
});

// ---- seams (issue 22): the user's cut lines on the source garments, each deleted as one undo step

const seamList = element<HTMLOListElement>('#seam-list');
let seamListKey = '';
function renderSeams(): void {
  const rows = app.job.garments.flatMap((garment, g) => (garment.seams ?? []).map((seam, index) => ({ g, index, points: seam.length, name: stemOf(garment.uri) })));
  const key = JSON.stringify(rows);
  if (key === seamListKey) return;
  seamListKey = key;
  seamList.replaceChildren(
    ...rows.map(({ g, index, points, name }) => {
      const item = document.createElement('li');
      item.dataset.seam = `${g}:${index}`;
      item.textContent = `${name} seam ${index + 1} (${points} points) `;
      const remove = document.createElement('button');
      remove.type = 'button';
      remove.textContent = '✕';
      remove.title = 'Delete this seam';
      remove.addEventListener('click', () => app.seamTool.deleteSeam(g, index));
      item.append(remove);
      return item;
    }),
  );
}

// ---- solver backend (issue 7): auto / CPU / GPU in the job's options.backend --------------------

const reflectBackend = mountBackendSetting(element<HTMLSelectElement>('#backend-select'), element('#backend-note'), app);
app.history.subscribe(() => reflectBackend());

// ---- texture, brush and view toggles --------------------------------------------------------

const textureSelect = element<HTMLSelectElement>('#texture-select');
const imageOption = new Option('your image', 'image');
textureSelect.add(imageOption);
function setGarmentTexture(texture: string): void {
  const garments = app.job.garments;
  const first = garments[0];
  if (!first || first.texture === texture) return;
  app.execute({ type: 'garments.set', from: garments, to: [{ ...first, texture }, ...garments.slice(1)] });
}
textureSelect.addEventListener('change', () => {
  if (textureSelect.value === 'image') textureFile.click();
  else setGarmentTexture(textureSelect.value);
});
const textureFile = element<HTMLInputElement>('#texture-file');
textureFile.addEventListener('change', () => {
  const file = textureFile.files?.[0];
  textureFile.value = '';
  if (!file) return;
  void file.arrayBuffer().then((buffer) => {
    const bytes = new Uint8Array(buffer);
    const png = bytes[0] === 0x89 && bytes[1] === 0x50;
    const jpeg = bytes[0] === 0xff && bytes[1] === 0xd8;
    if (!png && !jpeg) {
      errors.show(new Error(`Cannot use ${file.name} as the garment's texture: it is not a PNG or JPEG image`));
      reflect();
      return;
    }
    app.files.set(file.name, bytes);
    storeFile(file.name, bytes);
    setGarmentTexture(file.name);
  });
});
const brushRadius = element<HTMLInputElement>('#brush-radius');
const brushStrength = element<HTMLInputElement>('#brush-strength');
const readBrush = () => {
  app.brushTool.settings.radiusShare = Number(brushRadius.value);
  app.brushTool.settings.strength = Number(brushStrength.value);
  element('#brush-radius-value').textContent = `${(Number(brushRadius.value) * 100).toFixed(1)}% of the garment`;
  element('#brush-strength-value').textContent = `+${brushStrength.value}`;
};
brushRadius.addEventListener('input', readBrush);
brushStrength.addEventListener('input', readBrush);
readBrush();
for (const radio of document.querySelectorAll<HTMLInputElement>('input[name="brush-mode"]')) {
  radio.addEventListener('change', () => {
    app.brushTool.settings.mode = radio.value as 'paint' | 'erase' | 'logo';
    app.setTool('brush');
  });
}
element('#brush-button').addEventListener('click', () => app.setTool('brush'));
element('#weights-clear').addEventListener('click', () => {
  if (app.job.texture_weights.length > 0) app.execute({ type: 'weights.set', label: 'clear the weights', from: app.job.texture_weights, to: [] });
});
const showBefore = element<HTMLInputElement>('#show-before');
showBefore.addEventListener('change', () => app.setDisplay({ uvs: showBefore.checked ? 'before' : 'after' }));
for (const radio of document.querySelectorAll<HTMLInputElement>('input[name="heat"]')) {
  radio.addEventListener('change', () => app.setDisplay({ heat: radio.value as 'none' | 'distortion' | 'penetration' }));
}
const showScale = element<HTMLInputElement>('#show-scale');
showScale.addEventListener('change', () => app.setDisplay({ scaleField: showScale.checked }));
const showWireframe = element<HTMLInputElement>('#show-wireframe');
const setWireframe = (on: boolean) => {
  showWireframe.checked = on;
  for (const side of SIDES) viewports[side].wireframe = on;
  document.body.dataset.wireframe = String(on);
};
showWireframe.addEventListener('change', () => setWireframe(showWireframe.checked));
const legend = element<HTMLElement>('#legend');
const dabCount = element<HTMLElement>('#dab-count');

function reflectTexturePanel(): void {
  const texture = app.job.garments[0]?.texture ?? 'checker';
  const builtin = ['checker', 'stripes', 'logo'].includes(texture);
  imageOption.textContent = builtin ? 'your image…' : `image: ${texture.length > 24 ? `${texture.slice(0, 24)}…` : texture}`;
  textureSelect.value = builtin ? texture : 'image';
  const dabs = app.job.texture_weights.length;
  dabCount.textContent = dabs === 0 ? 'no weights' : `${dabs} weight dab${dabs === 1 ? '' : 's'}`;
  const lines = app.legend;
  if (legend.childElementCount !== lines.length || [...legend.children].some((item, k) => item.textContent !== lines[k])) {
    legend.replaceChildren(...lines.map((line) => Object.assign(document.createElement('li'), { textContent: line })));
  }
}

const clearAllButton = element<HTMLButtonElement>('#annotations-clear');
const progressStrip = element<HTMLElement>('#progress-strip');
const progressText = element<HTMLElement>('#progress-strip-text');
const progressBar = element<HTMLProgressElement>('#progress-strip-bar');
element('#progress-strip-cancel').addEventListener('click', () => app.cancelTransfer());

let lastStatus = '';
function reflect(): void {
  document.body.dataset.tool = app.tool;
  for (const button of toolButtons) button.setAttribute('aria-pressed', String(button.dataset.tool === app.tool));
  undoButton.disabled = !app.history.canUndo;
  redoButton.disabled = !app.history.canRedo;
  undoButton.title = app.history.undoLabel ? `Undo ${app.history.undoLabel} (Ctrl+Z)` : 'Undo (Ctrl+Z)';
  redoButton.title = app.history.redoLabel ? `Redo ${app.history.redoLabel} (Ctrl+Shift+Z)` : 'Redo (Ctrl+Shift+Z)';
  transferButton.disabled = app.transferring || app.suggestions.running;
  cancelButton.disabled = !app.transferring;
  if (app.statusLine !== lastStatus) {
    lastStatus = app.statusLine;
    status.textContent = app.statusLine;
  }
  clearAllButton.disabled = app.job.markers.length + app.job.loops.length === 0;
  progressStrip.hidden = !app.transferring;
  if (app.transferring) {
    const { text, share } = progressSummary(app.stages);
    if (progressText.textContent !== text) progressText.textContent = text;
    progressBar.value = share;
  }
  renderSlots(panel, app);
  renderMarkers(panel, app);
  renderLoops(panel, app);
  renderSeams();
  renderSuggest(panel, app);
  renderTransfer(panel, app);
  reflectTexturePanel();
  refreshDownloads();
}
app.subscribe(reflect);
app.history.subscribe(reflect);

// ---- keyboard --------------------------------------------------------------------------------

const help = element<HTMLElement>('#help');
const toggleHelp = () => (help.hidden = !help.hidden);
element('#help-button').addEventListener('click', toggleHelp);
element('#help-close').addEventListener('click', () => (help.hidden = true));
help.addEventListener('click', (event) => {
  if (event.target === help) help.hidden = true;
});

mountFirstSteps({ guide: element('#guide'), close: element('#guide-close'), show: element('#guide-show') }, () => (help.hidden = true));

const shortcuts: Shortcut[] = [
  shortcut('V', 'orbit the cameras (no tool)', keys.plain('v'), () => app.setTool('orbit')),
  shortcut('M', 'marker tool: click the source, then the target', keys.plain('m'), () => app.setTool('marker')),
  shortcut('L', 'loop tool: click round a body part', keys.plain('l'), () => app.setTool('loop')),
  shortcut('B', 'brush: paint texture weights on the transferred garment', keys.plain('b'), () => app.setTool('brush')),
  shortcut('X', 'seam tool: click points on a source garment, Enter ends the seam', keys.plain('x'), () => app.setTool('seam')),
  shortcut('Enter', 'end the seam being drawn (one undo step)', (e) => e.key === 'Enter' && app.tool === 'seam', () => app.seamTool.finish()),
  shortcut('N', 'end the loop: the next click starts a new one', keys.plain('n'), () => {
    app.setTool('loop');
    app.loopTool.finish();
  }),
  shortcut('Delete / Backspace', 'delete the selected marker', (e) => e.key === 'Delete' || e.key === 'Backspace', () => {
    app.markerTool.deleteSelected();
  }),
  shortcut('Ctrl+Z', 'undo', keys.withMod('z', false), () => app.undo()),
  shortcut('Ctrl+Shift+Z / Ctrl+Y', 'redo', (e) => keys.withMod('z', true)(e) || keys.withMod('y', false)(e), () => app.redo()),
  shortcut('T', 'run the transfer', keys.plain('t'), () => void app.transfer()),
  shortcut('Esc', 'cancel the transfer, the half-placed marker, or close this help', (e) => e.key === 'Escape', () => {
    if (!help.hidden) help.hidden = true;
    else if (app.transferring) app.cancelTransfer();
    else {
      app.markerTool.reset();
      app.loopTool.finish();
      app.brushTool.reset();
      app.seamTool.reset();
    }
  }),
  shortcut('F', 'frame both cameras on their models', keys.plain('f'), () => {
    for (const side of SIDES) viewports[side].frame();
  }),
  shortcut('S', 'share: put the job in a link', keys.plain('s'), () => void share()),
  shortcut('W', 'wireframe: show the triangles\' edges, or the surfaces again', keys.plain('w'), () => setWireframe(!showWireframe.checked)),
  shortcut('?', 'show or hide this help', (e) => e.key === '?', toggleHelp),
];
installShortcuts(shortcuts);
renderHelp(element('#help-keys'), shortcuts);

reflect();
void start();

declare global {
  interface Window {
    /** For the end-to-end tests and the console: the app and its job as JSON. */
    garmentApp?: { app: App; jobJson(): string; resultUvs(): number[] | null };
  }
}
window.garmentApp = { app, jobJson: () => serialiseJob(app.job), resultUvs: () => (app.resultUvs ? [...app.resultUvs] : null) };
