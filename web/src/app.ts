// The app: the job (with its undo history) is the state; the app keeps the two viewports, the
// solver's meshes, the tools' drawings and the transfer's result in step with it, and hosts the tools.
// Each responsibility lives in its own module under app/, with a narrow host interface:
// - side-loader.ts: loading what each side shows (only the side a change touches);
// - result-view.ts: the result on the target view, the View panel's toggles, the brush's tint and picks;
// - texture-resolves.ts: the UVs re-solved live while brushing, and the stroke's final solve;
// - loop-lengths.ts: the loops' lengths on each body; suggest.ts: Suggest and Mirror;
// - pointer-input.ts: the pointer routed to the tool in use.
// What stays here: the job's commands and what each change sets going, the transfer's run, drawing the
// annotations, and the tool host.
import { LoopLengths } from './app/loop-lengths';
import { SuggestController } from './app/suggest';
import { listenToPointer, type PointerTool } from './app/pointer-input';
import { MarkerPreviews } from './app/marker-previews';
import { type DisplayOptions, ResultView, sourceGarmentId } from './app/result-view';
import { SideLoader } from './app/side-loader';
import { stemOf, withShownBodyTextures } from './app/side-content';
import { TextureResolves } from './app/texture-resolves';
import { builtInPrint } from './app/textures';
import { withTextureFigures } from './app/result-math';
import { DoubleSide, Vector3 } from 'three';
import type { Command } from './job/commands';
import { JobHistory } from './job/history';
import { type Job, type JobSide, type Vec3, type WeightDab, jobProblem, serialiseJob } from './job/job';
import { LocalFiles } from './files';
import type { SolverClient } from './solver/client';
import { SolverInternalError, transferFailure } from './solver/errors';
import { withTexcoords } from './solver/glb';
import { NoTextureEditor, type TextureSolve, ResultEdits } from './solver/result-edits';
import { TransferClient, type TransferResult, isCancelled } from './solver/transfer-client';
import { type AppState, SIDES, type SideId } from './state';
import { BrushTool } from './tools/brush-tool';
import { type GarmentVertexPick, SeamTool } from './tools/seam-tool';
import { SeamPaths } from './viewport/seam-path';
import { LoopTool } from './tools/loop-tool';
import { MarkerTool } from './tools/marker-tool';
import type { ToolHost } from './tools/host';
import type { ToolPointer } from './tools/tool';
import type { ErrorList } from './ui/errors';
import { renderFigures } from './ui/figures';
import { type StageProgress, advanceStages, plannedStages } from './ui/progress';
import { type Handle, type Highlight, type LoopDrawing, type MarkerDot, type SeamDrawing, SideAnnotations, markerColor, markerKey } from './viewport/annotations';
import { MeshView } from './viewport/mesh-view';
import { AnimationPlayer } from './viewport/animation'; // rigging (issue 9)
import { BrushCursor } from './viewport/brush-cursor';
import { type SurfacePick, isOccluded, pickSurface, rayThrough } from './viewport/picking';
import { isProcedural } from './viewport/procedural';
import type { Viewport } from './viewport/viewport';

export interface SideDom {
  section: HTMLElement;
  figures: HTMLElement;
}

export interface AppParts {
  state: AppState;
  solver: SolverClient;
  viewports: Record<SideId, Viewport>;
  sides: Record<SideId, SideDom>;
  errors: ErrorList;
  /** The URL job URIs are relative to. */
  baseUri: string;
  transfer?: TransferClient;
}

/** The name the job goes to the solver under (its messages may start with it). */
const TRANSFER_JOB_NAME = 'job.json';

export type ToolId = 'orbit' | 'marker' | 'loop' | 'brush' | 'seam';

export type { DisplayOptions } from './app/result-view';
export { stemOf, withShownBodyTextures } from './app/side-content';

/** A loop side's measurement: the solver's answer for exactly these points, or why there is none. */

/** What changed, for the panels to redraw: the job, the tool, the transfer, the measurements. */
export type AppListener = () => void;

export class App implements ToolHost {
  readonly history: JobHistory;
  readonly files = new LocalFiles();
  readonly markerTool: MarkerTool;
  readonly loopTool: LoopTool;
  readonly brushTool: BrushTool;
  readonly seamTool: SeamTool;
  /** The seam being drawn, as the seam tool last showed it (garment, points), or null. */
  private seamPreview: { garment: number; points: Vec3[] } | null = null;
  /** Per source garment view, its edge graph, and the seams' drawn paths (by garment and points). */
  private readonly seamGraphs = new WeakMap<object, { graph: SeamPaths; lines: Map<string, Vec3[]> }>();
  /** Suggest and Mirror (issue 17): run in the transfer worker, each one undo step. */
  readonly suggestions: SuggestController;
  tool: ToolId = 'orbit';
  highlight: Highlight = { marker: null, loop: null };
  stages: StageProgress[] = [];
  transferState: 'idle' | 'running' | 'done' | 'failed' | 'cancelled' = 'idle';
  lastResult: TransferResult | null = null;
  /** The last result's garments with the target body (SPEC 3's `--with-body`), or null. */
  lastResultWithBody: Uint8Array | null = null;
  /** What the status bar says (set by the tools' hints and the transfer). */
  statusLine = '';
  readonly listeners = new Set<AppListener>();

  private readonly state: AppState;
  private readonly solver: SolverClient;
  private readonly transferClient: TransferClient;
  private readonly resultEdits = new ResultEdits();
  /** The UVs re-solved while brushing (app/texture-resolves.ts). */
  private readonly resolves: TextureResolves;
  /** Issue 18: a dragged target marker's garments previewed from the last transfer (app/marker-previews.ts). */
  private readonly markerPreviews: MarkerPreviews;
  private readonly annotations: Record<SideId, SideAnnotations>;
  /** Loads what each side shows (app/side-loader.ts). */
  private readonly loader: SideLoader;
  /** The loops' lengths on each body, kept current (app/loop-lengths.ts). */
  private readonly loopLengths: LoopLengths;
  /** The transfer's result on the target view, with the View panel's toggles (app/result-view.ts). */
  private readonly result: ResultView;
  // ---- rigging (issue 9): the animation timeline of a skinned target (viewport/animation.ts) ----
  private animation: AnimationPlayer | null = null;
  private animationPlayer(): AnimationPlayer {
    const shown = () => [this.bodyView('target')?.object, ...this.result.objects].filter((o): o is NonNullable<typeof o> => o !== undefined);
    if (!this.animation) {
      this.animation = new AnimationPlayer(this.parts.viewports.target, shown);
      this.animation.onPose = (poseOf) => this.annotations.target.pose(poseOf); // markers follow the clip (issue 23)
    }
    return this.animation;
  }
  // ---- end rigging ----
  /** The dabs a stroke in progress would leave (drawn as a tint), or null. */
  private brushPreview: WeightDab[] | null = null;
  /** The brush's footprint on the result, under the pointer (issue 23). */
  readonly brushCursor = new BrushCursor();
  private transferRun = 0;

  constructor(private readonly parts: AppParts, job: Job) {
    this.state = parts.state;
    this.solver = parts.solver;
    this.transferClient = parts.transfer ?? new TransferClient(this.resultEdits.createWorker);
    this.history = new JobHistory(job);
    this.loader = new SideLoader({
      state: this.state,
      solver: this.solver,
      viewports: parts.viewports,
      files: this.files,
      baseUri: parts.baseUri,
      textureSources: this.textureSources,
      job: () => this.job,
      garmentsGhosted: () => ghostsGarments(this.tool),
      clearing: (side) => {
        this.loopLengths.forgetSide(side);
        if (side === 'target') this.clearResult();
      },
      loaded: (side, body) => {
        if (body) this.annotations[side].radius = body.info.diagonal * 0.006;
        this.loopLengths.measureAll();
        this.drawSide(side);
      },
      showError: (error) => this.parts.errors.show(error),
    });
    this.result = new ResultView({
      solver: this.solver,
      viewports: parts.viewports,
      textureSources: this.textureSources,
      job: () => this.job,
      bodyView: (side) => this.bodyView(side),
      showError: (error) => this.parts.errors.show(error),
    });
    this.loopLengths = new LoopLengths({
      job: () => this.job,
      bodySolverId: (side) => this.bodyView(side)?.solverId,
      solver: this.solver,
      measured: (side) => {
        this.drawSide(side);
        this.emit();
      },
    });
    this.markerPreviews = new MarkerPreviews({
      job: () => this.job,
      available: () => this.result.previews && this.transferState === 'done' && this.resultEdits.available,
      preview: (job) => this.resultEdits.preview(serialiseJob(withShownBodyTextures(job)), TRANSFER_JOB_NAME),
      show: (garments) => this.result.showPreview(garments),
      restore: () => this.result.endPreview(),
      hint: (message) => this.hint(message),
      shown: (preview, count) => {
        performance.mark('marker-preview:shown');
        document.body.dataset.markerPreviews = String(count); // the e2e tests wait on it
        this.hint(`Preview of the marker's move (${Math.round(preview.ms)} ms); the full result follows when you let go`);
      },
    });
    this.resolves = new TextureResolves({
      available: () => this.resultEdits.available,
      solve: (dabs) => this.resultEdits.solve(dabs),
      apply: (solved, final, ms) => this.applySolvedUvs(solved, final, ms),
      failedFinal: (error) => {
        // the stroke's result from a whole transfer, which starts from scratch
        if (!(error instanceof NoTextureEditor)) this.hint(`The quick re-solve failed (${error instanceof Error ? error.message : String(error)}); transferring again`);
        void this.transfer();
      },
      stroking: () => this.brushTool.stroking,
    });
    this.suggestions = new SuggestController(
      {
        job: () => this.job,
        baseUri: parts.baseUri,
        transferring: () => this.transferring,
        execute: (command) => this.execute(command),
        localFiles: () => this.files.all(),
        snap: async (side, point) => {
          const body = this.bodyView(side);
          if (!body) throw new Error(`the ${side} body is not loaded yet`);
          return (await this.solver.closestPoint(body.solverId, point)).position;
        },
        diagonal: (side) => this.bodyView(side)?.info.diagonal ?? null,
        showError: (error) => this.parts.errors.show(error),
        changed: () => {
          document.body.dataset.suggest = this.suggestions.state; // the e2e tests wait on it
          this.redraw();
        },
      },
      this.transferClient,
    );
    this.markerTool = new MarkerTool(this);
    this.loopTool = new LoopTool(this);
    this.brushTool = new BrushTool(this);
    this.seamTool = new SeamTool(this);
    this.annotations = {
      source: new SideAnnotations(parts.viewports.source.container, 'source'),
      target: new SideAnnotations(parts.viewports.target.container, 'target'),
    };
    for (const side of SIDES) {
      const viewport = parts.viewports[side];
      viewport.scene.add(this.annotations[side].group);
      viewport.renderListeners.add(() => {
        const { width, height } = viewport.size;
        const body = this.bodyView(side);
        const eye = viewport.camera.position;
        const tolerance = this.annotations[side].radius * 1.5;
        this.annotations[side].placeLabels(viewport.camera, width, height, body ? (point) => isOccluded(body.object, eye, point, tolerance) : undefined);
      });
      listenToPointer(viewport.container, side, {
        activeTool: () => this.activeTool(),
        markerTool: this.markerTool,
        labelsAreHandles: () => !this.transferring && labelsAreHandles(this.tool),
        markerOnScreen: (index) => this.markerOnScreen(side, index),
        dragged: (tool, pointer) => {
          if (side === 'target' && tool === this.brushTool) this.showBrushCursor(pointer);
        },
        hovered: (pointer) => this.hoverAt(side, pointer),
        left: () => {
          if (this.highlight.marker !== null) this.setHighlight({ marker: null });
          if (side === 'target') this.showBrushCursor(null);
        },
      });
    }
    parts.viewports.target.scene.add(this.brushCursor.object);
    this.state.subscribe(() => this.reflectState());
    this.history.subscribe((_, command) => this.onJobChange(command));
    this.solver.onReset = () => {
      // The worker was replaced: the meshes it held are gone with it. Nothing the user made lived
      // there (the job, the dropped files are the app's), so both sides load again (issue 8).
      for (const side of SIDES) {
        if (this.state.sides[side].status === 'ready') {
          this.parts.viewports[side].clear();
          this.state.clear(side);
        }
        this.loader.forget(side);
      }
      this.parts.errors.show(new SolverInternalError('the solver restarted after a crash; your markers, loops, weights and files are kept and the meshes are loading again'));
      // The result's views went with the target's: so does its download.
      this.clearResult();
      if (this.transferState === 'done') this.transferState = 'idle';
      this.loopLengths.clear();
      void this.loadMeshes();
    };
  }

  get job(): Job {
    return this.history.job;
  }

  private get textureSources() {
    return { files: this.files, baseUri: this.parts.baseUri, solver: this.solver };
  }

  subscribe(listener: AppListener): () => void {
    this.listeners.add(listener);
    return () => this.listeners.delete(listener);
  }

  /** Opens `job` as a fresh start (no undo past it) and loads its meshes. */
  async open(job: Job): Promise<void> {
    this.markerTool.pending = null;
    this.markerTool.selected = null;
    this.loopTool.active = null;
    this.discardResult();
    this.history.reset(job);
    await this.loadMeshes();
  }

  /** Runs `command` as one undo step. */
  execute(command: Command): void {
    this.history.execute(command);
  }

  undo(): void {
    this.history.undo();
  }

  redo(): void {
    this.history.redo();
  }

  /** Resolves when both sides show what the job names (loaded or failed). */
  loadMeshes(): Promise<void> {
    return this.loader.loadMeshes();
  }

  /**
   * Starts the transfer worker and its wasm ahead of the first run. Called once the page is drawn:
   * started during the load, its wasm compile competed with the mesh imports for the CPU (first
   * render ~2.1 s -> see scripts/bench-startup.mjs for the figures after).
   */
  warmUpTransfer(): void {
    this.transferClient.warmUp();
  }

  /** The job's mesh and texture URIs that are bare file names (dropped files), in job order. */
  localFilesNamed(): string[] {
    const job = this.job;
    const textures = job.garments.map((garment) => garment.texture ?? '').filter((texture) => texture && !isProcedural(texture));
    const uris = [job.source_body.uri, ...job.garments.map((garment) => garment.uri), job.target_body.uri, ...textures];
    return [...new Set(uris)].filter((uri) => !uri.includes('/') && !/^[a-z][a-z0-9+.-]*:/i.test(uri));
  }

  /** The dropped files the job names that the page does not hold (a link from another computer). */
  missingLocalFiles(): string[] {
    return this.localFilesNamed().filter((uri) => !this.files.has(uri));
  }

  /** Reloads the sides that use any of `names` (files just dropped that the job already named). */
  reloadFiles(names: string[]): Promise<void> {
    return this.loader.reloadFiles(names);
  }

  setTool(tool: ToolId): void {
    if (this.tool === tool) return;
    this.markerTool.reset();
    this.loopTool.finish();
    this.brushTool.reset();
    this.seamTool.reset();
    this.tool = tool;
    if (tool !== 'brush') this.showBrushCursor(null);
    // Picking is on the body: while a marker or loop is placed, the source garments are see-through.
    for (const view of this.parts.viewports.source.contents) if (view.role === 'garment') view.setGhosted(ghostsGarments(tool));
    if (tool === 'seam') this.hint('Seam: click points on a source garment along the cut; Enter or a double click ends the seam');
    if (tool === 'brush') this.hint(this.result.mapsOntoSource ? 'Brush: paint on the transferred garment (target); the UVs re-solve when a stroke ends' : 'Brush: run Transfer first; the brush paints the transferred garment');
    this.applyTint();
    this.redraw();
  }

  setHighlight(highlight: Partial<Highlight>): void {
    const next = { ...this.highlight, ...highlight };
    if (next.marker === this.highlight.marker && next.loop === this.highlight.loop) return;
    this.highlight = next;
    this.redraw();
  }

  /** The measured length of loop `index` on `side`, or why there is none. */
  loopMeasurement(index: number, side: JobSide): { length: number | null; error: string | null; pending: boolean } {
    return this.loopLengths.measurement(index, side);
  }


  // ---- transfer -------------------------------------------------------------------------------

  /** Runs the job through the solver in the transfer worker; the result replaces the last one. */
  async transfer(): Promise<boolean> {
    const job = this.job;
    const problem = this.suggestions.running ? 'the suggestion is still running: wait for it' : jobProblem(job);
    if (problem) {
      this.parts.errors.show(new Error(`Cannot transfer: ${problem}`));
      return false;
    }
    const run = ++this.transferRun;
    this.stages = plannedStages(job.garments.map((garment) => stemOf(garment.uri)));
    this.transferState = 'running';
    this.statusLine = 'Transferring…';
    document.body.dataset.transfer = 'running';
    this.emit();
    let result: TransferResult;
    try {
      result = await this.transferClient.run(
        { jobText: serialiseJob(withShownBodyTextures(job)), jobName: TRANSFER_JOB_NAME, baseUri: this.parts.baseUri, localFiles: this.files.all() },
        (line, atMs) => {
          if (run !== this.transferRun) return;
          this.stages = advanceStages(this.stages, line, atMs);
          this.emit();
        },
      );
    } catch (error) {
      if (run !== this.transferRun) return false;
      const cancelled = isCancelled(error);
      this.transferState = cancelled ? 'cancelled' : 'failed';
      this.statusLine = cancelled ? 'Transfer cancelled' : 'Transfer failed';
      document.body.dataset.transfer = this.transferState;
      if (!cancelled) this.parts.errors.show(transferFailure(error, TRANSFER_JOB_NAME));
      this.emit();
      return false;
    }
    if (run !== this.transferRun) return false;
    // Marks for finding a long task at the end of a run (the performance panel, or tests' traces).
    performance.mark('transfer:received');
    try {
      await this.showResult(job, result);
      performance.mark('transfer:shown');
    } catch (error) {
      this.transferState = 'failed';
      document.body.dataset.transfer = 'failed';
      this.parts.errors.show(error);
      this.emit();
      return false;
    }
    this.stages = advanceStages(this.stages, 'done', result.totalMs);
    this.lastResult = result;
    this.lastResultWithBody = this.resultEdits.lastGlbWithBody;
    // rigging (issue 9): a skinned target's clips with the garment on (viewport/animation.ts)
    void this.animationPlayer().show(this.lastResultWithBody ?? new Uint8Array()).catch((error) => this.parts.errors.show(error));
    this.transferState = 'done';
    this.statusLine = `Transferred in ${Math.round(result.totalMs)} ms`;
    await this.parts.viewports.target.nextFrame();
    performance.mark('transfer:drawn');
    // The panels (the report's rows, laid out in the next frame) change in a task of their own: in
    // the same task as the result's first frame, a software GL went over 100 ms (133 ms once).
    await new Promise((resolve) => setTimeout(resolve, 0));
    document.body.dataset.transfer = 'done';
    this.emit();
    return true;
  }

  cancelTransfer(): void {
    if (!this.transferClient.cancel()) return;
    // The next run needs a fresh worker: start it now (starting one costs the main thread a moment,
    // better spent on the click that cancelled than on the next run).
    this.transferClient.warmUp();
  }

  get transferring(): boolean {
    return this.transferState === 'running';
  }

  private async showResult(job: Job, result: TransferResult): Promise<void> {
    await this.loader.settled();
    await this.result.show(job, result); // the views it drew go once the new ones are built
    this.lastResult = null;
    this.lastResultWithBody = null;
    this.animation?.clear(); // rigging (issue 9)
    this.resolves.reset();
    this.applyDisplay();
    await this.result.addToViewport();
  }

  /**
   * The result stops being the current job's (another demo, an opened job, a new body or garment):
   * it goes from the view and from the download, and a run still going is dropped (issue 23: the
   * download was the previous character's file).
   */
  private discardResult(): void {
    if (this.transferring) {
      this.transferRun++;
      if (this.transferClient.cancel()) this.transferClient.warmUp();
    }
    this.clearResult();
    if (this.transferState === 'idle' && this.stages.length === 0) return;
    this.transferState = 'idle';
    this.stages = [];
    this.statusLine = '';
    document.body.dataset.transfer = 'idle';
  }

  /** Takes the result off the target view; the download goes with it (they are one thing). */
  private clearResult(): void {
    this.lastResult = null;
    this.lastResultWithBody = null;
    this.animation?.clear(); // rigging (issue 9)
    this.result.clear();
  }

  /** The solver id of source garment `index` (job order) as loaded, or null. */
  private sourceGarmentId(index: number): number | null {
    return sourceGarmentId(this.parts.viewports.source, index);
  }

  // ---- display toggles and the brush ----------------------------------------------------------

  get hasResult(): boolean {
    return this.result.present;
  }

  /** The result on screen, which Result ↓ downloads and the Pattern view cuts; null once it left the view. */
  get resultOnScreen(): TransferResult | null {
    return this.transferState === 'done' ? this.lastResult : null;
  }

  /** The print each garment of the result is drawn with, in the job's order (null: none). */
  get resultPrints(): (string | null)[] {
    return this.result.prints;
  }

  /** The result's UVs as drawn now (#R x 2), or null without a result. */
  get resultUvs(): Float32Array | null {
    return this.result.drawnUvs;
  }

  get display(): DisplayOptions {
    return this.result.display;
  }

  /** One line per shown heat map: what its colours span (for the View panel). */
  get legend(): string[] {
    return this.result.legend;
  }

  setDisplay(change: Partial<DisplayOptions>): void {
    this.result.display = { ...this.result.display, ...change };
    this.applyDisplay();
    this.emit();
  }

  /** Puts the toggles on the views, and the brush's tint on the result. */
  private applyDisplay(): void {
    this.result.applyDisplay();
    this.applyTint();
  }

  /** While the brush is on, the result is tinted by its weights (1 = untinted). */
  private applyTint(): void {
    this.result.tint(this.tool === 'brush' ? { dabs: this.brushPreview ?? this.job.texture_weights, garment: this.brushTool.garment } : null);
  }

  pickGarment(pointer: ToolPointer): Vec3 | null {
    return this.result.pickOnSource(this.rayAt('target', pointer));
  }

  /** The source garment vertex nearest the garment surface under the pointer (the seam tool's pick). */
  pickGarmentVertex(pointer: ToolPointer): GarmentVertexPick | null {
    const ray = this.rayAt('source', pointer);
    const garments = this.parts.viewports.source.contents.filter((view) => view.role === 'garment');
    let best: (GarmentVertexPick & { distance: number }) | null = null;
    for (const [garment, view] of garments.entries()) {
      const pick = pickSurface(view.object, ray, DoubleSide);
      if (!pick) continue;
      const distance = ray.ray.origin.distanceTo(new Vector3(...pick.position));
      if (best && best.distance <= distance) continue;
      const corner = pick.barycentric.indexOf(Math.max(...pick.barycentric));
      const index = view.object.geometry.getIndex()?.getX(3 * pick.face + corner) ?? 0;
      const at = view.object.geometry.getAttribute('position');
      best = { garment, position: [at.getX(index), at.getY(index), at.getZ(index)], distance };
    }
    return best ? { garment: best.garment, position: best.position } : null;
  }

  previewSeam(garment: number, points: Vec3[] | null): void {
    this.seamPreview = points ? { garment, points: [...points] } : null;
    this.drawSide('source');
  }

  /** Seam `points` on source garment `garment` as the pattern cuts it (along the garment's edges). */
  private seamLine(garment: number, points: Vec3[]): Vec3[] {
    const view = this.parts.viewports.source.contents.filter((v) => v.role === 'garment')[garment];
    if (!view || points.length < 2) return points;
    let entry = this.seamGraphs.get(view);
    if (!entry) {
      const geometry = view.object.geometry;
      const index = geometry.getIndex();
      if (!index) return points;
      entry = { graph: new SeamPaths({ positions: geometry.getAttribute('position').array, indices: index.array, renderToVertex: view.renderToVertex }), lines: new Map() };
      this.seamGraphs.set(view, entry);
    }
    const key = JSON.stringify(points);
    let line = entry.lines.get(key);
    if (!line) {
      line = entry.graph.polyline(points);
      entry.lines.set(key, line);
    }
    return line;
  }

  /** The user's seams for a pattern request: the source garments' solver ids and their seams, or
   * undefined when no garment has one (or the garments are not loaded). */
  seamRequest(): { garments: number[]; seams: Vec3[][][] } | undefined {
    const seams = this.job.garments.map((garment) => garment.seams ?? []);
    if (seams.every((list) => list.length === 0)) return undefined;
    const ids = this.job.garments.map((_, k) => this.sourceGarmentId(k));
    if (ids.some((id) => id === null)) return undefined;
    return { garments: ids as number[], seams };
  }

  garmentDiagonal(): number | null {
    return this.parts.viewports.source.contents.find((view) => view.role === 'garment')?.info.diagonal ?? null;
  }

  previewWeights(dabs: WeightDab[] | null): void {
    this.brushPreview = dabs;
    this.applyTint();
    if (dabs && this.job.garments[0]?.texture !== 'logo') this.resolves.live(dabs);
  }

  /** The texture weights changed: the logo follows its dab, and the UVs are solved again. */
  private onWeightsChange(): void {
    const garment = this.job.garments[0];
    if (garment?.texture === 'logo') {
      const sourceView = this.parts.viewports.source.contents.find((view) => view.role === 'garment');
      const job = this.job;
      if (sourceView) {
        // the solver draws the logo where the first dab puts it, as the export will
        builtInPrint(this.textureSources, sourceView.solverId, 'logo', job, 0).then(
          (texture) => {
            if (this.job !== job) return texture.dispose();
            sourceView.setTexture(texture);
            // the source view owns it (disposing closes its bitmap); the result is drawn again by the transfer below
            this.result.setPrint(texture);
            this.parts.viewports.source.requestRender();
            this.parts.viewports.target.requestRender();
          },
          (error: unknown) => this.parts.errors.show(error),
        );
      }
    }
    if (!this.result.present && !this.transferring) return;
    // The logo's image moves with the first dab: only a new transfer re-bakes the export's texture.
    if (garment?.texture === 'logo' || !this.resultEdits.available || this.transferring) {
      void this.transfer();
      return;
    }
    void this.resolves.solve(this.job.texture_weights, true);
  }

  /**
   * A re-solve of the UVs (texture-resolves.ts) on screen; `final`: the stroke is committed, so the
   * download and the report follow too. False when no result takes it.
   */
  private applySolvedUvs(solved: TextureSolve, final: boolean, ms: number): boolean {
    if (!this.lastResult || !this.result.setSolvedUvs(solved.uvs)) return false;
    this.applyDisplay();
    if (final) {
      this.lastResult = { ...this.lastResult, glb: withTexcoords(this.lastResult.glb, solved.uvs), report: withTextureFigures(this.lastResult.report, solved.figures) };
      if (this.lastResultWithBody) this.lastResultWithBody = withTexcoords(this.lastResultWithBody, solved.uvs);
      this.statusLine = `UVs re-solved in ${Math.round(ms)} ms (${String(solved.figures.iterations ?? '?')} iterations)`;
    }
    document.body.dataset.texture = final ? 'solved' : 'live';
    this.emit();
    return true;
  }

  // ---- tool host ------------------------------------------------------------------------------

  pickBody(side: JobSide, pointer: ToolPointer): SurfacePick | null {
    const body = this.bodyView(side);
    if (!body) return null;
    return pickSurface(body.object, this.rayAt(side, pointer));
  }

  handleAt(side: JobSide, pointer: ToolPointer): Handle | null {
    // A dot behind the body (a marker on its far side) is not under the pointer: the click is on the body.
    const ray = this.rayAt(side, pointer);
    const body = this.bodyView(side);
    const hit = body ? pickSurface(body.object, ray) : null;
    const reach = hit ? ray.ray.origin.distanceTo(new Vector3(...hit.position)) + 1.5 * this.annotations[side].radius : Infinity;
    return this.annotations[side].handleAt(ray, reach);
  }

  setOrbit(side: JobSide, enabled: boolean): void {
    this.parts.viewports[side].controls.enabled = enabled;
  }

  hint(message: string): void {
    this.statusLine = message;
    this.emit();
  }

  previewMarker(index: number, side: JobSide, position: Vec3): void {
    this.annotations[side].moveMarker(index, position);
    this.parts.viewports[side].requestRender();
    this.markerPreviews.moved(index, side, position);
  }

  previewLoopPoint(index: number, side: JobSide, at: number, position: Vec3): void {
    this.loopLengths.preview(index, side, at, position);
    this.drawSide(side);
  }


  endPreview(): void {
    this.loopLengths.endPreview();
    void this.markerPreviews.cancelled();
    this.redraw();
  }

  redraw(): void {
    for (const side of SIDES) this.drawSide(side);
    this.emit();
  }

  // ---- internals ------------------------------------------------------------------------------

  private onJobChange(command: Command | null): void {
    const meshesChange = (c: Command): boolean =>
      c.type === 'mesh.set' || c.type === 'garments.set' || c.type === 'job.replace' || (c.type === 'batch' && c.commands.some(meshesChange));
    // A new print for the garment keeps the result until the transfer it starts (below) replaces it.
    const printOnly = command?.type === 'garments.set' && command.from.length === command.to.length && command.from.every((g, k) => g.uri === command.to[k]?.uri);
    if (command !== null && meshesChange(command) && !printOnly) this.discardResult();
    const bodyChange = (c: Command): boolean => c.type === 'mesh.set' || c.type === 'job.replace' || (c.type === 'batch' && c.commands.some(bodyChange));
    if (command === null || bodyChange(command)) this.suggestions.bodiesChanged();
    if (command === null || meshesChange(command)) void this.loadMeshes();
    if (command && (command.type === 'loop.point.move' || command.type === 'job.replace')) this.loopLengths.endPreview();
    const weightsChange = (c: Command): boolean => c.type === 'weights.set' || (c.type === 'batch' && c.commands.some(weightsChange));
    if (command && weightsChange(command)) this.onWeightsChange();
    // Issue 18: a target marker dragged over the result (previewed meanwhile) ends in the full transfer.
    if (command?.type === 'marker.move' && this.markerPreviews.ended()) void this.markerPreviews.settled().then(() => this.transfer());
    // A new print for the garment: the result is made again with it (the export carries the texture).
    if (printOnly && this.result.present) {
      void this.loadMeshes().then(() => this.transfer());
    }
    if (this.markerTool.selected !== null && this.markerTool.selected >= this.job.markers.length) this.markerTool.selected = null;
    if (this.loopTool.active !== null && this.loopTool.active >= this.job.loops.length) this.loopTool.active = null;
    this.loopLengths.measureAll();
    this.redraw();
  }

  private emit(): void {
    for (const listener of this.listeners) listener();
  }

  private bodyView(side: SideId): MeshView | undefined {
    if (this.state.sides[side].status !== 'ready') return undefined;
    return this.parts.viewports[side].contents.find((view) => view.role === 'body');
  }

  private rayAt(side: SideId, pointer: ToolPointer) {
    const viewport = this.parts.viewports[side];
    const { width, height } = viewport.size;
    return rayThrough(viewport.camera, pointer.x, pointer.y, width, height);
  }





  private drawSide(side: SideId): void {
    const job = this.job;
    const showTools = true;
    const markers: MarkerDot[] = showTools
      ? job.markers.map((marker, index) => {
          // a suggestion of low confidence is ringed on the target, where it was placed (issue 17)
          const check = side === 'target' && this.suggestions.marks.ofMarker(marker)?.low === true;
          return { index, position: marker[side], color: markerColor(markerKey(marker)), ...(marker.name ? { name: marker.name } : {}), ...(check ? { check } : {}) };
        })
      : [];
    if (side === 'source' && this.markerTool.pending) {
      markers.push({ index: job.markers.length, position: this.markerTool.pending, color: '#ffffff', pending: true });
    }
    const loops: LoopDrawing[] = job.loops.map((_, index) => {
      return { index, points: this.loopLengths.pointsOf(index, side), path: this.loopLengths.pathOf(index, side) };
    });
    const selected = this.tool === 'marker' ? this.markerTool.selected : null;
    const highlight = { ...this.highlight, loop: this.highlight.loop ?? (this.tool === 'loop' ? this.loopTool.active : null) };
    const seams: SeamDrawing[] = [];
    if (side === 'source') {
      for (const [g, garment] of job.garments.entries()) for (const points of garment.seams ?? []) seams.push({ points, path: this.seamLine(g, points) });
      if (this.seamPreview) seams.push({ points: this.seamPreview.points, path: this.seamLine(this.seamPreview.garment, this.seamPreview.points), pending: true });
    }
    this.annotations[side].draw(markers, loops, highlight, selected, seams);
    this.parts.viewports[side].requestRender();
  }

  /** The tool the buttons chose, or null while orbiting. */
  private activeTool(): PointerTool | null {
    return this.tool === 'marker' ? this.markerTool : this.tool === 'loop' ? this.loopTool : this.tool === 'brush' ? this.brushTool : this.tool === 'seam' ? this.seamTool : null;
  }

  /**
   * Shows the brush's footprint where `pointer` is over the transferred garment (null, another
   * tool, or off the garment: hidden): a dab's radius, scaled by how much the triangle there grew.
   */
  private showBrushCursor(pointer: ToolPointer | null): void {
    const diagonal = this.garmentDiagonal();
    const was = this.brushCursor.radius;
    const camera = this.parts.viewports.target.camera;
    const footprint = pointer && this.tool === 'brush' && diagonal !== null ? this.result.footprintAt(this.rayAt('target', pointer), camera.position, this.brushTool.settings.radiusShare * diagonal) : null;
    if (!footprint) this.brushCursor.hide();
    else this.brushCursor.show(footprint.position, footprint.normal, footprint.radius);
    document.body.dataset.brushCursor = this.brushCursor.radius === null ? '' : this.brushCursor.radius.toFixed(5);
    if (was !== null || this.brushCursor.radius !== null) this.parts.viewports.target.requestRender();
  }

  /** Where marker `index`'s dot is drawn on `side`'s canvas, in CSS pixels, or null. */
  private markerOnScreen(side: SideId, index: number): ToolPointer | null {
    const marker = this.job.markers[index];
    if (!marker) return null;
    const viewport = this.parts.viewports[side];
    const { width, height } = viewport.size;
    const projected = new Vector3(...marker[side]).project(viewport.camera);
    return { x: ((projected.x + 1) / 2) * width, y: ((1 - projected.y) / 2) * height };
  }

  private hoverAt(side: SideId, pointer: ToolPointer): void {
    if (side === 'target') this.showBrushCursor(pointer);
    const handle = this.handleAt(side, pointer);
    this.setHighlight({ marker: handle?.kind === 'marker' ? handle.index : null });
    this.parts.viewports[side].container.style.cursor = handle ? 'grab' : this.tool === 'orbit' ? '' : 'crosshair';
  }

  private reflectState(): void {
    for (const side of SIDES) {
      const sideState = this.state.sides[side];
      const dom = this.parts.sides[side];
      if (dom.section.dataset.state !== sideState.status) dom.section.dataset.state = sideState.status;
      renderFigures(
        dom.figures,
        sideState.assets.map((asset) => ({ role: asset.role, info: asset.info })),
      );
    }
  }
}

/** A marker's label is a handle (a press on it moves the marker) while orbiting or placing markers;
 * under the loop, brush and seam tools a press on it is the tool's, so a label over the surface never
 * swallows a loop point, a stroke or a seam point. */
function labelsAreHandles(tool: ToolId): boolean {
  return tool === 'orbit' || tool === 'marker';
}

/** Marker and loop picks are on the body: the source garments are see-through while they are placed. */
function ghostsGarments(tool: ToolId): boolean {
  return tool === 'marker' || tool === 'loop';
}
