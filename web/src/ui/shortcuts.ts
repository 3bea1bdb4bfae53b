// Keyboard shortcuts: one table drives both the key handling and the help overlay ('?'). Keys are
// ignored while the focus is in a text field, so typing a loop's name never switches tools.

export interface Shortcut {
  keys: string;
  what: string;
  /** True when `event` is this shortcut. */
  matches(event: KeyboardEvent): boolean;
  run(): void;
}

const plain = (key: string) => (event: KeyboardEvent) => !event.ctrlKey && !event.metaKey && !event.altKey && event.key.toLowerCase() === key;
const withMod = (key: string, shift: boolean) => (event: KeyboardEvent) =>
  (event.ctrlKey || event.metaKey) && event.shiftKey === shift && event.key.toLowerCase() === key;

export function shortcut(keys: string, what: string, matches: (event: KeyboardEvent) => boolean, run: () => void): Shortcut {
  return { keys, what, matches, run };
}

export const keys = { plain, withMod };

export function isTyping(target: EventTarget | null): boolean {
  return (
    target instanceof HTMLElement &&
    (target.isContentEditable || (target instanceof HTMLInputElement && target.type !== 'file' && target.type !== 'checkbox') || target instanceof HTMLTextAreaElement)
  );
}

export function installShortcuts(shortcuts: Shortcut[]): void {
  window.addEventListener('keydown', (event) => {
    if (isTyping(event.target)) return;
    const found = shortcuts.find((entry) => entry.matches(event));
    if (!found) return;
    event.preventDefault();
    found.run();
  });
}

export function renderHelp(list: HTMLElement, shortcuts: Shortcut[]): void {
  list.replaceChildren(
    ...shortcuts.flatMap((entry) => {
      const term = document.createElement('dt');
      for (const [k, part] of entry.keys.split(' / ').entries()) {
        if (k > 0) term.append(' / ');
        const key = document.createElement('kbd');
        key.textContent = part;
        term.append(key);
      }
      const detail = document.createElement('dd');
      detail.textContent = entry.what;
      return [term, detail];
    }),
  );
}
