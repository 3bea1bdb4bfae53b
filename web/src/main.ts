// Entry point: finds the page's parts, starts the solver client and the app, and loads the preset
// named in the URL (`?preset=fox`), else the default one. `document.body.dataset.ready` becomes
// "true" once both sides are loaded and drawn ("error" if one failed): the end-to-end test waits on it.
import { App, type SideDom } from './app';
import { PRESETS, presetById } from './presets';
import { SolverClient } from './solver/client';
import { AppState, SIDES, type SideId } from './state';
import { ErrorList } from './ui/errors';
import { Viewport } from './viewport/viewport';

function element<T extends HTMLElement>(selector: string): T {
  const found = document.querySelector<T>(selector);
  if (!found) throw new Error(`the page has no ${selector}`);
  return found;
}

const params = new URLSearchParams(location.search);

const sides = {} as Record<SideId, SideDom>;
const viewports = {} as Record<SideId, Viewport>;
for (const side of SIDES) {
  const section = element<HTMLElement>(`#side-${side}`);
  sides[side] = { section, figures: element<HTMLElement>(`#side-${side} .figures`) };
  viewports[side] = new Viewport(element<HTMLElement>(`#side-${side} .viewport`));
}

const state = new AppState();
const errors = new ErrorList(element('#errors'));
const solver = new SolverClient();
const app = new App({ state, solver, viewports, sides, errors, baseUri: document.baseURI });
const status = element<HTMLElement>('#status');

const select = element<HTMLSelectElement>('#preset-select');
for (const preset of PRESETS) select.add(new Option(preset.label, preset.id));

async function show(presetId: string | null): Promise<void> {
  const preset = presetById(presetId);
  select.value = preset.id;
  document.body.dataset.ready = 'false';
  status.textContent = `Loading ${preset.label}…`;
  const started = performance.now();
  await app.loadPreset(preset);
  if (state.preset !== preset) return; // another preset was chosen meanwhile
  if (!state.ready) {
    status.textContent = 'Loading failed';
    document.body.dataset.ready = 'error';
    return;
  }
  await Promise.all(SIDES.map((side) => viewports[side].nextFrame()));
  status.textContent = `Loaded in ${Math.round(performance.now() - started)} ms`;
  document.body.dataset.ready = 'true';
}

select.addEventListener('change', () => {
  const url = new URL(location.href);
  url.searchParams.set('preset', select.value);
  history.replaceState(null, '', url);
  void show(select.value);
});

void show(params.get('preset'));
