// The pointer on a viewport, routed to the tool in use (issue 19: was part of app.ts). A press goes
// to the active tool before OrbitControls sees it (so grabbing a handle can stop the camera); a press
// on a marker's label grabs that marker while labels are handles (orbiting or placing markers); moves
// and releases follow the press anywhere on the page; a pointer that only hovers highlights what is
// under it.
import type { JobSide } from '../job/job';
import type { ToolPointer } from '../tools/tool';

/** What a tool answers to: a press on a side, then moves and a release anywhere. */
export interface PointerTool {
  press(side: JobSide, pointer: ToolPointer): void;
  pointerMove(pointer: ToolPointer): void;
  release(pointer: ToolPointer): void;
}

/** The marker tool, which a label's press also drives (the label's offset from its dot kept). */
export interface MarkerPointerTool extends PointerTool {
  press(side: JobSide, pointer: ToolPointer, label?: { index: number; offset: ToolPointer }): void;
}

/** What the routing reads from the app, each at the moment of the event. */
export interface PointerHost {
  /** The tool the buttons chose (null: orbiting). */
  activeTool(): PointerTool | null;
  readonly markerTool: MarkerPointerTool;
  /** Whether a press on a marker's label grabs the marker now. */
  labelsAreHandles(): boolean;
  /** Where marker `index`'s dot is drawn on this side's canvas, or null. */
  markerOnScreen(index: number): ToolPointer | null;
  /** The pointer moved during a press with `tool`. */
  dragged(tool: PointerTool, pointer: ToolPointer): void;
  /** The pointer moved over the viewport with no press. */
  hovered(pointer: ToolPointer): void;
  /** The pointer left the viewport with no press. */
  left(): void;
}

/** Routes `container`'s pointer events (side `side`) to `host`'s tools. */
export function listenToPointer(container: HTMLElement, side: JobSide, host: PointerHost): void {
  const pointerOf = (event: PointerEvent): ToolPointer => {
    const box = container.getBoundingClientRect();
    return { x: event.clientX - box.left, y: event.clientY - box.top };
  };
  let pressing = false;
  // A press on a marker's label: the drag is the marker tool's while it lasts, whatever the tool.
  let labelGrab = false;
  const activeTool = () => (labelGrab ? host.markerTool : host.activeTool());
  container.addEventListener(
    'pointerdown',
    (event) => {
      const label = event.target instanceof HTMLElement ? event.target.closest<HTMLElement>('.marker-label[data-marker]:not(.pending)') : null;
      if (label && event.button === 0 && host.labelsAreHandles()) {
        const index = Number(label.dataset.marker);
        const pointer = pointerOf(event);
        const dot = host.markerOnScreen(index);
        if (dot) {
          event.preventDefault();
          labelGrab = true;
          pressing = true;
          host.markerTool.press(side, pointer, { index, offset: { x: dot.x - pointer.x, y: dot.y - pointer.y } });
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
      host.dragged(tool, pointerOf(event));
      return;
    }
    if (event.target instanceof Node && container.contains(event.target)) host.hovered(pointerOf(event));
  });
  window.addEventListener('pointerup', (event) => {
    const tool = activeTool();
    if (!pressing || !tool) return;
    pressing = false;
    tool.release(pointerOf(event));
    labelGrab = false;
  });
  container.addEventListener('pointerleave', () => {
    if (!pressing) host.left();
  });
}
