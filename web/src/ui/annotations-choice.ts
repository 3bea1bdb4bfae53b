// After a new body comes in while the job has markers or loops (issue 23): a bar asks whether they
// stay (they were placed on the old body) or go, in one undo step. Never silent, never automatic:
// the markers may be right (the same character re-exported) or meaningless (another species).
import type { App } from '../app';
import { stemOf } from '../app';
import { type Command, clearAnnotations } from '../job/commands';
import type { Job } from '../job/job';

/** The question to ask after `commands` ran on `before`, or null when no body changed or nothing was placed. */
export function annotationsQuestion(before: Job, commands: Command[]): string | null {
  const bodies = commands.flatMap((command) => (command.type === 'mesh.set' ? [command] : []));
  const markers = before.markers.length;
  const loops = before.loops.length;
  if (bodies.length === 0 || markers + loops === 0) return null;
  const counted = (n: number, what: string) => (n > 0 ? `${n} ${what}${n === 1 ? '' : 's'}` : '');
  const placed = [counted(markers, 'marker'), counted(loops, 'loop')].filter(Boolean).join(' and ');
  const changed = bodies
    .map((command) => `the ${command.slot === 'target_body' ? 'target' : 'source'} body is now ${command.to.uri} (was ${stemOf(command.from.uri)})`)
    .join('; ');
  const verb = markers + loops === 1 ? 'was' : 'were';
  return `${changed.charAt(0).toUpperCase()}${changed.slice(1)}. The ${placed} ${verb} placed on the old body and may not sit on the new one: keep them, clear them and place new ones, or have new ones suggested?`;
}

export interface AnnotationsChoiceDom {
  box: HTMLElement;
  text: HTMLElement;
  keep: HTMLButtonElement;
  clear: HTMLButtonElement;
  /** "Suggest new ones" (issue 17): clear them and suggest the template on the new body, one undo step. */
  suggest: HTMLButtonElement;
  /** The Markers panel's "Clear all". */
  clearAll: HTMLButtonElement;
}

/** Wires the bar and "Clear all"; returns `offer`, to call after a drop's commands ran. */
export function mountAnnotationsChoice(dom: AnnotationsChoiceDom, app: App): (before: Job, commands: Command[]) => void {
  let askedFor: Job | null = null;
  const clearAll = () => {
    const command = clearAnnotations(app.job);
    if (command) app.execute(command);
  };
  dom.keep.addEventListener('click', () => (dom.box.hidden = true));
  dom.clear.addEventListener('click', () => {
    dom.box.hidden = true;
    clearAll();
  });
  dom.suggest.addEventListener('click', () => {
    dom.box.hidden = true;
    void app.suggestions.suggest(true);
  });
  dom.clearAll.addEventListener('click', clearAll);
  // Any other edit (an undo of the drop, a marker placed) answers the question too.
  app.history.subscribe((job) => {
    if (!dom.box.hidden && job !== askedFor) dom.box.hidden = true;
  });
  return (before, commands) => {
    const question = annotationsQuestion(before, commands);
    if (!question) return;
    dom.text.textContent = question;
    dom.box.hidden = false;
    askedFor = app.job;
  };
}
