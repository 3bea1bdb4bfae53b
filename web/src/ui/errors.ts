// Errors shown in the page (never `alert`): one line each, dismissable.
import { describeError } from '../solver/errors';

export class ErrorList {
  constructor(private readonly container: HTMLElement) {}

  show(error: unknown): void {
    const line = document.createElement('div');
    line.className = 'error';
    const text = document.createElement('span');
    text.textContent = describeError(error);
    const close = document.createElement('button');
    close.type = 'button';
    close.textContent = '×';
    close.title = 'Dismiss';
    close.addEventListener('click', () => line.remove());
    line.append(text, close);
    this.container.append(line);
  }

  clear(): void {
    this.container.replaceChildren();
  }
}
