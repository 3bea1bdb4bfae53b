// The app: the job (with its undo history) is the state; the app keeps the two viewports, the
// solver's meshes, the tools' drawings and the transfer's result in step with it. Loading a side asks
// the solver worker for each mesh, builds its view, and frames the camera on the result; a change of
// the job's meshes reloads only the side it touches.
import { LoopLengths } from './app/loop-lengths';
import { SuggestController } from './app/suggest';
import { builtInPrint, textureFor } from './app/textures';
import { distortionColours, gatherPositions, gatherUvs, glbOrderOf, penetratingRenderVertices, penetrationColours, scaleFieldColours, withTextureFigures } from './app/result-math';
import { inBackground } from './background';
import { DoubleSide, type Texture, Vector3 } from 'three';
import type { Command } from './job/commands';
import { JobHistory } from './job/history';
import { type Job, type JobSide, type MeshRef, type Vec3, type WeightDab, jobProblem, serialiseJob } from './job/job';
import { LocalFiles } from './files';
import { PRESETS, type SideContent, resolveUri } from './presets';
import type { SolverClient } from './solver/client';
import { SolverInternalError, transferFailure } from './solver/errors';
import type { LoadedMesh, RenderBuffers } from './solver/protocol';
import { sceneMeshes, withOnlyMesh, withTexcoords } from './solver/glb';
import { NoTextureEditor, type TextureSolve, TextureEdits } from './solver/texture-edits';
import { TransferClient, type TransferResult, isCancelled } from './solver/transfer-client';
import { type AppState, SIDES, type SideId } from './state';
import { BrushTool, vertexWeights } from './tools/brush-tool';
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
import { resultToSourceCorners, triangleAnisotropy } from './viewport/heat-map';
import { MeshView } from './viewport/mesh-view';
import { AnimationPlayer } from './viewport/animation'; // rigging (issue 9)
import { BrushCursor, triangleGrowth } from './viewport/brush-cursor';
import { type SurfacePick, isOccluded, pickSurface, preparePicking, rayThrough, verticesInside } from './viewport/picking';
import { isProcedural } from './viewport/procedural';
import { decodeTexture, pixelsTexture } from './viewport/texture';
import { DEFAULT_VIEW_DIRECTION, type Viewport } from './viewport/viewport';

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

/** What the views show beside the plain result: the toggles of the View panel. */
export interface DisplayOptions {
  /** The result with its re-solved UVs ("after") or the source UVs carried along ("before"). */
  uvs: 'after' | 'before';
  /** A heat map on the result: texture anisotropy per triangle, or garment vertices inside the body. */
  heat: 'none' | 'distortion' | 'penetration';
  /** The transfer's scale field as a heat map on the source body. */
  scaleField: boolean;
}

/** The transferred first garment as drawn, with what the toggles and the brush need. */
interface ShownResult {
  view: MeshView;
  buffers: RenderBuffers;
  /** The source garment's render buffers, and result render vertex -> source render vertex. */
  source: RenderBuffers | null;
  corners: Uint32Array | null;
  afterUvs: Float32Array;
  beforeUvs: Float32Array | null;
  /** Result render vertex -> vertex of the glb's first primitive (the texture editor's order), or null. */
  glbOrder: Uint32Array | null;
  /** Computed when first shown. */
  anisotropy: { after?: Float32Array; before?: Float32Array };
  inside?: Uint8Array;
  scaleValues: number[] | null;
}

type SideAsset = SideContent['assets'][number];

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
  display: DisplayOptions = { uvs: 'after', heat: 'none', scaleField: false };
  /** One line per shown heat map: what its colours span (for the View panel). */
  legend: string[] = [];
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
  private readonly textureEdits = new TextureEdits();
  /** Live re-solves during a stroke: one in flight, the latest dabs waiting; off when solves are slow. */
  private liveTexture = { busy: false, queued: null as WeightDab[] | null, lastMs: 0, liveMs: 0, liveSolves: 0, seq: 0, applied: 0 };
  private readonly annotations: Record<SideId, SideAnnotations>;
  private readonly loadedKey: Record<SideId, string | null> = { source: null, target: null };
  private readonly sideLoads: Record<SideId, Promise<void>> = { source: Promise.resolve(), target: Promise.resolve() };
  /** The loops' lengths on each body, kept current (app/loop-lengths.ts). */
  private readonly loopLengths: LoopLengths;
  private resultView: MeshView | null = null;
  /** A layered result's further garments (the first is `resultView`), each with its own texture. */
  private resultLayers: { view: MeshView; solverId: number }[] = [];
  // ---- rigging (issue 9): the animation timeline of a skinned target (viewport/animation.ts) ----
  private animation: AnimationPlayer | null = null;
  private animationPlayer(): AnimationPlayer {
    const shown = () => [this.bodyView('target')?.object, this.resultView?.object, ...this.resultLayers.map((l) => l.view.object)].filter((o): o is NonNullable<typeof o> => o !== undefined);
    if (!this.animation) {
      this.animation = new AnimationPlayer(this.parts.viewports.target, shown);
      this.animation.onPose = (poseOf) => this.annotations.target.pose(poseOf); // markers follow the clip (issue 23)
    }
    return this.animation;
  }
  // ---- end rigging ----
  private resultSolverId: number | null = null;
  private shown: ShownResult | null = null;
  /** The dabs a stroke in progress would leave (drawn as a tint), or null. */
  private brushPreview: WeightDab[] | null = null;
  /** The brush's footprint on the result, under the pointer (issue 23). */
  readonly brushCursor = new BrushCursor();
  private transferRun = 0;
  /** A 1-pixel image with which the garment shader is compiled in the target view ahead of the first result. */
  private prewarmed: Texture | null = null;

  constructor(private readonly parts: AppParts, job: Job) {
    this.state = parts.state;
    this.solver = parts.solver;
    this.transferClient = parts.transfer ?? new TransferClient(this.textureEdits.createWorker);
    this.history = new JobHistory(job);
    this.loopLengths = new LoopLengths({
      job: () => this.job,
      bodySolverId: (side) => this.bodyView(side)?.solverId,
      solver: this.solver,
      measured: (side) => {
        this.drawSide(side);
        this.emit();
      },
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
      this.listenToPointer(side);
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
        this.loadedKey[side] = null;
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
  async loadMeshes(): Promise<void> {
    for (const side of SIDES) {
      const content = this.sideContentOf(side);
      const key = contentKey(content);
      if (this.loadedKey[side] === key) continue;
      this.loadedKey[side] = key;
      this.sideLoads[side] = this.loadSide(side, content);
    }
    await Promise.all(SIDES.map((side) => this.sideLoads[side]));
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
  async reloadFiles(names: string[]): Promise<void> {
    for (const side of SIDES) {
      const uses = this.sideContentOf(side).assets.some((asset) => names.includes(asset.ref.uri) || names.includes(asset.ref.texture ?? ''));
      if (uses) this.loadedKey[side] = null;
    }
    await this.loadMeshes();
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
    if (tool === 'brush') this.hint(this.shown?.corners ? 'Brush: paint on the transferred garment (target); the UVs re-solve when a stroke ends' : 'Brush: run Transfer first; the brush paints the transferred garment');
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
    this.lastResultWithBody = this.textureEdits.lastGlbWithBody;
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
    await Promise.all([this.sideLoads.source, this.sideLoads.target]);
    // The glb is parsed in the session worker; here only its buffers are wrapped (no copy). A layered
    // result holds one mesh per garment: each is loaded and drawn on its own, with its own texture;
    // the first (the innermost) is the one the brush and the toggles work on.
    const meshes = sceneMeshes(result.glb);
    const layers = meshes.length > 1 ? meshes.map((mesh) => withOnlyMesh(result.glb, mesh)) : [result.glb.slice()];
    const loaded = await this.solver.loadMesh('result.glb', layers[0] ?? result.glb.slice());
    const garment = job.garments[0] ?? { uri: 'result.glb' };
    const source = this.sourceGarmentBuffers();
    let corners: Uint32Array | null = null;
    try {
      corners = source ? resultToSourceCorners(loaded.buffers, source) : null;
    } catch {
      corners = null; // a result whose garment does not match the source's first: no brush, no before/after
    }
    const texture = await this.resultTexture(garment, loaded, source, job);
    const view = new MeshView(loaded, 'garment', texture);
    view.object.name = 'result';
    const further: { view: MeshView; solverId: number }[] = [];
    for (let k = 1; k < layers.length; k++) {
      const layer = await this.solver.loadMesh(`result-${k}.glb`, layers[k] as Uint8Array);
      const layerTexture = await this.resultTexture(job.garments[k] ?? { uri: `result-${k}.glb` }, layer, null, job, k);
      const layerView = new MeshView(layer, 'garment', layerTexture);
      layerView.object.name = `result ${k}`;
      further.push({ view: layerView, solverId: layer.id });
    }
    this.clearResult();
    this.resultView = view;
    this.resultLayers = further;
    this.resultSolverId = loaded.id;
    const scale = (result.report.scale ?? {}) as { values?: unknown };
    this.shown = {
      view,
      buffers: loaded.buffers,
      source,
      corners,
      afterUvs: loaded.buffers.uvs,
      beforeUvs: source && corners && source.uvs.length > 0 ? gatherUvs(source.uvs, corners) : null,
      glbOrder: corners ? glbOrderOf(result.glb, loaded.buffers) : null,
      anisotropy: {},
      scaleValues: Array.isArray(scale.values) ? (scale.values as number[]) : null,
    };
    // The penetration view shows the vertices the report counts (SPEC's signed distance, on the
    // garment as written); the view's own test only where the result does not map onto the source.
    const counted = penetratingRenderVertices(result.report, corners, source?.renderToVertex ?? null);
    if (counted) this.shown.inside = counted;
    this.liveTexture.liveSolves = 0;
    this.applyDisplay();
    await this.parts.viewports.target.addPrepared(view);
    for (const layer of further) await this.parts.viewports.target.addPrepared(layer.view);
  }

  /**
   * The result's texture: the image the export embeds, so the view shows the print the download has,
   * at its density (issue 23: the preview drew the checker 3.85 times denser on the cow, 13 on a
   * lion). Only a result whose glb carries no image falls back to the app's built-in.
   */
  private async resultTexture(garment: Job['garments'][number], loaded: LoadedMesh, source: RenderBuffers | null, job: Job, index = 0): Promise<Texture | null> {
    if (!loaded.info.has_uvs) return null;
    if (loaded.texture) {
      const texture = await decodeTexture(new Blob([loaded.texture.bytes as BlobPart], { type: loaded.texture.mime }), garment.texture ?? 'image');
      return texture;
    }
    const sourceGarment = this.sourceGarmentId(index);
    if (isProcedural(garment.texture) && sourceGarment !== null) return builtInPrint(this.textureSources, sourceGarment, garment.texture, job, index);
    try {
      return await textureFor({ uri: garment.uri, texture: garment.texture }, loaded, this.job, this.textureSources);
    } catch (error) {
      this.parts.errors.show(error);
      return null;
    }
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
    if (this.resultView) this.parts.viewports.target.remove(this.resultView);
    if (this.resultSolverId !== null) inBackground(this.solver.freeMesh(this.resultSolverId), 'freeing a mesh in the solver');
    for (const layer of this.resultLayers) {
      this.parts.viewports.target.remove(layer.view);
      inBackground(this.solver.freeMesh(layer.solverId), 'freeing a mesh in the solver');
    }
    this.resultLayers = [];
    this.resultView = null;
    this.resultSolverId = null;
    this.shown = null;
  }

  /** The solver id of source garment `index` (job order) as loaded, or null. */
  private sourceGarmentId(index: number): number | null {
    return this.parts.viewports.source.contents.filter((v) => v.role === 'garment')[index]?.solverId ?? null;
  }

  /** The first source garment's render buffers, read back from its drawn geometry. */
  private sourceGarmentBuffers(): RenderBuffers | null {
    const view = this.parts.viewports.source.contents.find((v) => v.role === 'garment');
    if (!view) return null;
    const geometry = view.object.geometry;
    const uv = geometry.getAttribute('uv');
    return {
      positions: geometry.getAttribute('position').array as Float32Array,
      normals: geometry.getAttribute('normal').array as Float32Array,
      uvs: uv ? (uv.array as Float32Array) : new Float32Array(0),
      indices: geometry.getIndex()?.array as Uint32Array,
      renderToVertex: view.renderToVertex,
    };
  }

  // ---- display toggles and the brush ----------------------------------------------------------

  get hasResult(): boolean {
    return this.shown !== null;
  }

  /** The result on screen, which Result ↓ downloads and the Pattern view cuts; null once it left the view. */
  get resultOnScreen(): TransferResult | null {
    return this.transferState === 'done' ? this.lastResult : null;
  }

  /** The print each garment of the result is drawn with, in the job's order (null: none). */
  get resultPrints(): (string | null)[] {
    return this.resultView ? [this.resultView, ...this.resultLayers.map((l) => l.view)].map((v) => v.currentTexture?.name ?? null) : [];
  }

  /** The result's UVs as drawn now (#R x 2), or null without a result. */
  get resultUvs(): Float32Array | null {
    return this.shown ? (this.shown.view.object.geometry.getAttribute('uv')?.array as Float32Array | undefined) ?? null : null;
  }

  setDisplay(change: Partial<DisplayOptions>): void {
    this.display = { ...this.display, ...change };
    this.applyDisplay();
    this.emit();
  }

  /** Puts the toggles on the views: the result's UVs and heat map, the scale field on the source. */
  private applyDisplay(): void {
    const legend: string[] = [];
    const shown = this.shown;
    const { uvs, heat, scaleField } = this.display;
    if (shown) {
      const before = uvs === 'before' && shown.beforeUvs !== null;
      shown.view.setUvs(before ? (shown.beforeUvs as Float32Array) : shown.afterUvs);
      // The print is drawn as exported (resultTexture): the same image at the same density.
      let colours: Float32Array | null = null;
      let per: 'triangle' | 'vertex' = 'triangle';
      if (heat === 'distortion' && shown.source && shown.corners) {
        const key = before ? 'before' : 'after';
        const values = (shown.anisotropy[key] ??= triangleAnisotropy(shown.buffers, shown.source, shown.corners, before ? (shown.beforeUvs as Float32Array) : shown.afterUvs));
        const map = distortionColours(values, shown.buffers, key);
        colours = map.colours;
        legend.push(map.legend);
      } else if (heat === 'penetration') {
        const body = this.bodyView('target');
        if (body) {
          // The vertices the report counts (SPEC's signed distance, on the garment as written), where
          // the result maps onto the source garment; the view's own test only where it does not.
          shown.inside ??= verticesInside(shown.buffers.positions, body.object, 0.001 * body.info.diagonal);
          const map = penetrationColours(shown.inside);
          colours = map.colours;
          per = 'vertex';
          legend.push(map.legend);
        }
      }
      shown.view.setHeatMap(colours, per);
    }
    const body = this.bodyView('source');
    // Only a view that changed is drawn again: on a software GL a frame of each view in one task is
    // what the long-task test catches at the end of a transfer.
    const sourceChanged = body !== undefined && (body.showsHeatMap || scaleField);
    if (body) {
      const values = scaleField ? shown?.scaleValues : null;
      if (values && values.length > 0) {
        const map = scaleFieldColours(values, body.renderToVertex);
        body.setHeatMap(map.colours, 'vertex');
        legend.push(map.legend);
      } else {
        body.setHeatMap(null, 'vertex');
        if (scaleField) legend.push('scale field: run Transfer first (the scale stage computes it)');
      }
    }
    if (heat !== 'none' && !shown) legend.push(`${heat}: run Transfer first`);
    else if (heat === 'distortion' && !shown?.corners) legend.push('distortion: shown for a single garment only');
    this.legend = legend;
    this.applyTint();
    if (shown) this.parts.viewports.target.requestRender();
    if (sourceChanged) this.parts.viewports.source.requestRender();
  }

  /** While the brush is on, the result is tinted by its weights (1 = untinted). */
  private applyTint(): void {
    const shown = this.shown;
    if (!shown) return;
    if (this.tool !== 'brush' || !shown.source || !shown.corners) {
      shown.view.setTint(null);
      return;
    }
    const positions = gatherPositions(shown.source.positions, shown.corners);
    const weights = vertexWeights(positions, this.brushPreview ?? this.job.texture_weights, this.brushTool.garment);
    const tint = new Float32Array(weights.length * 3);
    for (const [k, w] of weights.entries()) {
      const t = Math.min(1, (w - 1) / 20);
      tint.set([1, 1 - 0.45 * t, 1 - 0.8 * t], 3 * k);
    }
    shown.view.setTint(tint);
    this.parts.viewports.target.requestRender();
  }

  pickGarment(pointer: ToolPointer): Vec3 | null {
    const shown = this.shown;
    if (!shown?.source || !shown.corners) return null;
    const pick = pickSurface(shown.view.object, this.rayAt('target', pointer), DoubleSide);
    if (!pick) return null;
    const point = [0, 0, 0];
    for (let c = 0; c < 3; c++) {
      const corner = shown.corners[shown.buffers.indices[3 * pick.face + c] as number] as number;
      const weight = pick.barycentric[c] as number;
      for (let axis = 0; axis < 3; axis++) point[axis] = (point[axis] as number) + weight * (shown.source.positions[3 * corner + axis] as number);
    }
    return point as Vec3;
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
    if (dabs) this.solveLive(dabs);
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
            this.shown?.view.setTexture(texture, false);
            this.parts.viewports.source.requestRender();
            this.parts.viewports.target.requestRender();
          },
          (error: unknown) => this.parts.errors.show(error),
        );
      }
    }
    if (!this.shown && !this.transferring) return;
    // The logo's image moves with the first dab: only a new transfer re-bakes the export's texture.
    if (garment?.texture === 'logo' || !this.textureEdits.available || this.transferring) {
      void this.transfer();
      return;
    }
    void this.solveTexture(this.job.texture_weights, true);
  }

  /**
   * Re-solves the UVs with `dabs` in the transfer worker's texture editor and shows them. `final`:
   * the stroke is committed, so the download and the report follow too. Falls back to a whole
   * transfer when the editor is gone.
   */
  private async solveTexture(dabs: WeightDab[], final: boolean): Promise<void> {
    const live = this.liveTexture;
    const seq = ++live.seq;
    const started = performance.now();
    let solved: TextureSolve;
    try {
      solved = await this.textureEdits.solve(dabs);
    } catch (error) {
      // The editor is gone, or its solve failed (it can, after many warm re-solves: see
      // docs/texture/README.md): no more live solves for this result, and the stroke's
      // result comes from a whole transfer, which starts from scratch.
      live.liveMs = Infinity;
      if (!final) return;
      if (!(error instanceof NoTextureEditor)) this.hint(`The quick re-solve failed (${error instanceof Error ? error.message : String(error)}); transferring again`);
      void this.transfer();
      return;
    }
    live.lastMs = performance.now() - started;
    if (!final) {
      live.liveMs = live.lastMs;
      live.liveSolves++;
    }
    const shown = this.shown;
    if (seq < live.applied || !shown?.glbOrder || !this.lastResult) return;
    live.applied = seq;
    shown.afterUvs = gatherUvs(solved.uvs, shown.glbOrder);
    shown.anisotropy = {};
    this.applyDisplay();
    if (final) {
      this.lastResult = { ...this.lastResult, glb: withTexcoords(this.lastResult.glb, solved.uvs), report: withTextureFigures(this.lastResult.report, solved.figures) };
      if (this.lastResultWithBody) this.lastResultWithBody = withTexcoords(this.lastResultWithBody, solved.uvs);
      this.statusLine = `UVs re-solved in ${Math.round(live.lastMs)} ms (${String(solved.figures.iterations ?? '?')} iterations)`;
    }
    document.body.dataset.texture = final ? 'solved' : 'live';
    this.emit();
  }

  /** During a stroke: re-solve live while solves are quick, one at a time. */
  private solveLive(dabs: WeightDab[]): void {
    const live = this.liveTexture;
    // Live re-solves during a stroke took 30-40 ms each here (the first after a transfer ~140 ms; a
    // stroke's final solve, to convergence, 0.5-0.7 s): live while they stay under 300 ms, one in flight.
    const quick = live.liveSolves < 2 || live.liveMs <= 300;
    if (!this.textureEdits.available || !quick || this.job.garments[0]?.texture === 'logo') return;
    if (live.busy) {
      live.queued = dabs;
      return;
    }
    live.busy = true;
    void this.solveTexture(dabs, false).finally(() => {
      live.busy = false;
      const next = live.queued;
      live.queued = null;
      if (next && this.brushTool.stroking) this.solveLive(next);
    });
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
  }

  previewLoopPoint(index: number, side: JobSide, at: number, position: Vec3): void {
    this.loopLengths.preview(index, side, at, position);
    this.drawSide(side);
  }


  endPreview(): void {
    this.loopLengths.endPreview();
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
    // A new print for the garment: the result is made again with it (the export carries the texture).
    if (printOnly && this.shown) {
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

  private listenToPointer(side: SideId): void {
    const container = this.parts.viewports[side].container;
    const pointerOf = (event: PointerEvent): ToolPointer => {
      const box = container.getBoundingClientRect();
      return { x: event.clientX - box.left, y: event.clientY - box.top };
    };
    let pressing = false;
    // A marker's label is a handle with any tool: its drag is the marker tool's while it lasts.
    let labelGrab = false;
    const activeTool = () =>
      labelGrab || this.tool === 'marker'
        ? this.markerTool
        : this.tool === 'loop'
          ? this.loopTool
          : this.tool === 'brush'
            ? this.brushTool
            : this.tool === 'seam'
              ? this.seamTool
              : null;
    // Capture phase: the tool sees the press before OrbitControls, so grabbing a handle can stop
    // the camera from orbiting.
    container.addEventListener(
      'pointerdown',
      (event) => {
        const label = event.target instanceof HTMLElement ? event.target.closest<HTMLElement>('.marker-label[data-marker]:not(.pending)') : null;
        if (label && event.button === 0 && !this.transferring && labelsAreHandles(this.tool)) {
          const index = Number(label.dataset.marker);
          const pointer = pointerOf(event);
          const dot = this.markerOnScreen(side, index);
          if (dot) {
            event.preventDefault();
            labelGrab = true;
            pressing = true;
            this.markerTool.press(side, pointer, { index, offset: { x: dot.x - pointer.x, y: dot.y - pointer.y } });
            return;
          }
        }
        const tool = activeTool();
        if (!tool || event.button !== 0) return;
        pressing = true;
        tool.press(side, pointerOf(event));
      },
      { capture: true },
    );
    window.addEventListener('pointermove', (event) => {
      const tool = activeTool();
      if (pressing && tool) {
        tool.pointerMove(pointerOf(event));
        if (side === 'target' && tool === this.brushTool) this.showBrushCursor(pointerOf(event));
        return;
      }
      if (event.target instanceof Node && container.contains(event.target)) this.hoverAt(side, pointerOf(event));
    });
    window.addEventListener('pointerup', (event) => {
      const tool = activeTool();
      if (!pressing || !tool) return;
      pressing = false;
      tool.release(pointerOf(event));
      labelGrab = false;
    });
    container.addEventListener('pointerleave', () => {
      if (!pressing && this.highlight.marker !== null) this.setHighlight({ marker: null });
      if (!pressing && side === 'target') this.showBrushCursor(null);
    });
  }

  /**
   * Shows the brush's footprint where `pointer` is over the transferred garment (null, another
   * tool, or off the garment: hidden): a dab's radius, scaled by how much the triangle there grew.
   */
  private showBrushCursor(pointer: ToolPointer | null): void {
    const shown = this.shown;
    const diagonal = this.garmentDiagonal();
    const was = this.brushCursor.radius;
    const pick = pointer && this.tool === 'brush' && shown?.source && shown.corners && diagonal !== null ? pickSurface(shown.view.object, this.rayAt('target', pointer), DoubleSide) : null;
    if (!pick || !shown?.source || !shown.corners || diagonal === null) {
      this.brushCursor.hide();
    } else {
      const after = [0, 1, 2].map((c) => new Vector3().fromArray(shown.buffers.positions, 3 * (shown.buffers.indices[3 * pick.face + c] as number))) as [Vector3, Vector3, Vector3];
      const before = [0, 1, 2].map((c) => new Vector3().fromArray(shown.source!.positions, 3 * (shown.corners![shown.buffers.indices[3 * pick.face + c] as number] as number))) as [Vector3, Vector3, Vector3];
      const normal = after[1].clone().sub(after[0]).cross(after[2].clone().sub(after[0]));
      // the side of the garment the eye is on
      if (normal.dot(this.parts.viewports.target.camera.position.clone().sub(after[0])) < 0) normal.negate();
      this.brushCursor.show(new Vector3(...pick.position), normal, this.brushTool.settings.radiusShare * diagonal * triangleGrowth(after, before));
    }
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

  private sideContentOf(side: SideId): SideContent {
    const job = this.job;
    if (side === 'target') {
      return { assets: [{ role: 'body', ref: { uri: job.target_body.uri, ...bodyTexture(job.target_body) } }], view: presetView(job.target_body.uri) };
    }
    return {
      assets: [
        { role: 'body', ref: { uri: job.source_body.uri, ...bodyTexture(job.source_body) } },
        ...job.garments.map((garment) => ({ role: 'garment' as const, ref: { ...garment } })),
      ],
    };
  }

  private clearSide(side: SideId): void {
    for (const asset of this.state.sides[side].assets) inBackground(this.solver.freeMesh(asset.solverId), 'freeing a mesh in the solver');
    this.loopLengths.forgetSide(side);
    if (side === 'target') this.clearResult();
    this.parts.viewports[side].clear();
    this.state.clear(side);
  }

  private async loadSide(side: SideId, { assets, view }: SideContent): Promise<void> {
    this.clearSide(side);
    const generation = this.state.beginLoad(side);
    const viewport = this.parts.viewports[side];
    // All meshes of a side load at once (the worker queues them); the side shows when all are in.
    const settled = await Promise.allSettled(assets.map((asset) => this.loadAsset(asset)));
    if (performance.getEntriesByName(`app:${side}-meshes`).length === 0) performance.mark(`app:${side}-meshes`);
    const failure = settled.find((result): result is PromiseRejectedResult => result.status === 'rejected');
    const loaded = settled.flatMap((result) => (result.status === 'fulfilled' ? [result.value] : []));
    if (failure || !this.state.isCurrent(side, generation)) {
      for (const { loaded: mesh, view: meshView } of loaded) {
        meshView.dispose();
        inBackground(this.solver.freeMesh(mesh.id), 'freeing a mesh in the solver');
      }
      if (failure && this.state.failLoad(side, generation, String(failure.reason))) {
        this.parts.errors.show(failure.reason);
      }
      return;
    }
    for (const [index, { loaded: mesh, view: meshView }] of loaded.entries()) {
      const asset = assets[index] as SideAsset;
      this.state.addAsset(side, generation, { role: asset.role, uri: asset.ref.uri, solverId: mesh.id, info: mesh.info });
      if (asset.role === 'garment') meshView.setGhosted(ghostsGarments(this.tool));
      viewport.add(meshView);
    }
    const body = viewport.contents.find((meshView) => meshView.role === 'body');
    if (body) {
      preparePicking(body.object);
      this.annotations[side].radius = body.info.diagonal * 0.006;
    }
    viewport.frame(viewport.contentBounds(), view ? new Vector3(...view) : DEFAULT_VIEW_DIRECTION);
    if (side === 'target' && !this.prewarmed) {
      // a 1-pixel image: the garment shader with a map compiles here, not at the result's first frame
      this.prewarmed = pixelsTexture(new Uint8ClampedArray([255, 255, 255, 255]), 'prewarm');
      viewport.prewarm(MeshView.materialFor('garment', this.prewarmed));
    }
    this.state.finishLoad(side, generation);
    this.loopLengths.measureAll();
    this.drawSide(side);
  }

  private async loadAsset(asset: SideAsset): Promise<{ loaded: LoadedMesh; view: MeshView }> {
    const local = this.files.get(asset.ref.uri);
    const loaded = local
      ? await this.solver.loadMesh(asset.ref.uri, local, this.files.othersThan(asset.ref.uri))
      : await this.solver.loadMeshFromUrl(resolveUri(asset.ref.uri, this.parts.baseUri));
    let texture: Texture | null = null;
    try {
      texture = await textureFor(asset.ref, loaded, this.job, this.textureSources);
      return { loaded, view: viewOf(loaded, asset, texture) };
    } catch (error) {
      texture?.dispose();
      inBackground(this.solver.freeMesh(loaded.id), 'freeing a mesh in the solver');
      throw error;
    }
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

/** The view of a loaded mesh; buffers that disagree are the solver's bug, reported as such. */
function viewOf(loaded: LoadedMesh, asset: SideAsset, texture: Texture | null): MeshView {
  try {
    return new MeshView(loaded, asset.role, texture);
  } catch (error) {
    if (error instanceof RangeError) {
      throw new SolverInternalError(`the solver's render buffers disagree: ${error.message}`, asset.ref.uri);
    }
    throw error;
  }
}



/** Marker and loop picks are on the body: the source garments are see-through while they are placed. */
/** A marker's label is a handle (a press on it moves the marker) while orbiting or placing markers;
 * under the loop, brush and seam tools a press on it is the tool's, so a label over the surface never
 * swallows a loop point, a stroke or a seam point. */
function labelsAreHandles(tool: ToolId): boolean {
  return tool === 'orbit' || tool === 'marker';
}

function ghostsGarments(tool: ToolId): boolean {
  return tool === 'marker' || tool === 'loop';
}



function contentKey(content: SideContent): string {
  return JSON.stringify([content.assets.map(({ role, ref }) => [role, ref.uri, ref.texture ?? null]), content.view ?? null]);
}

/**
 * A body's display texture: the job's (`target_body.texture`), else a preset's for the same file
 * (spot.obj names no material: its preset gives the image).
 */
function bodyTexture({ uri, texture }: MeshRef): { texture?: string } {
  if (texture) return { texture };
  for (const preset of PRESETS) {
    for (const body of [preset.source.body, preset.target.body]) {
      if (body.uri === uri && body.texture) return { texture: body.texture };
    }
  }
  return {};
}

/**
 * `job` with each body's texture as the view shows it where the job names none (a preset's image for
 * its file), so the +body download wears what is on screen (issue 23: the cow lost spot.png).
 */
export function withShownBodyTextures(job: Job): Job {
  const shown = (body: MeshRef): MeshRef => (body.texture ? body : { ...body, ...bodyTexture(body) });
  return { ...job, source_body: shown(job.source_body), target_body: shown(job.target_body) };
}

function presetView(uri: string): SideContent['view'] {
  return PRESETS.find((preset) => preset.target.body.uri === uri)?.target.view;
}

export function stemOf(uri: string): string {
  const name = uri.slice(uri.lastIndexOf('/') + 1).split(/[?#]/, 1)[0] ?? uri;
  return name.replace(/\.[^.]*$/, '');
}
