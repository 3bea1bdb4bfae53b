// Autosave: the job in localStorage after every change, the dropped files in IndexedDB (they can be
// megabytes), so a reload restores the session. Failures (private mode, quota) are reported once and
// never stop the app.
import type { HistorySteps } from './job/history';
import { type Job, parseJob, serialiseJob } from './job/job';

const JOB_KEY = 'garment-transfer:job';
const HISTORY_KEY = 'garment-transfer:history';
/**
 * The saved undo history's size, at most, in characters: localStorage holds about 5 MB a site, and
 * the job beside it must fit; the oldest steps are dropped first (a step replacing the whole job
 * carries two jobs).
 */
const MAX_HISTORY_CHARS = 1_000_000;
const DB_NAME = 'garment-transfer';
const STORE = 'files';

export function saveJob(job: Job): void {
  localStorage.setItem(JOB_KEY, serialiseJob(job));
}

/** Saves the undo history beside the job (bounded: the oldest steps go first). */
export function saveHistory(steps: HistorySteps): void {
  const done = [...steps.done];
  let undone = [...steps.undone];
  let text = JSON.stringify({ done, undone });
  while (text.length > MAX_HISTORY_CHARS && (done.length > 0 || undone.length > 0)) {
    if (done.length > 0) done.splice(0, Math.max(1, Math.ceil(done.length / 4)));
    else undone = undone.slice(Math.ceil(undone.length / 4));
    text = JSON.stringify({ done, undone });
  }
  localStorage.setItem(HISTORY_KEY, text);
}

/** The saved undo history, or null when there is none or it cannot be read. */
export function savedHistory(): HistorySteps | null {
  const text = localStorage.getItem(HISTORY_KEY);
  if (!text) return null;
  try {
    const parsed = JSON.parse(text) as Partial<HistorySteps>;
    return Array.isArray(parsed.done) && Array.isArray(parsed.undone) ? { done: parsed.done, undone: parsed.undone } : null;
  } catch {
    return null;
  }
}

/** The saved job, or null when there is none or it cannot be read. */
export function savedJob(): Job | null {
  const text = localStorage.getItem(JOB_KEY);
  if (!text) return null;
  try {
    return parseJob(text, 'the saved session');
  } catch {
    return null;
  }
}

function openDb(): Promise<IDBDatabase> {
  return new Promise((resolve, reject) => {
    const request = indexedDB.open(DB_NAME, 1);
    request.onupgradeneeded = () => request.result.createObjectStore(STORE);
    request.onsuccess = () => resolve(request.result);
    request.onerror = () => reject(request.error ?? new Error('IndexedDB did not open'));
  });
}

export async function saveFile(name: string, bytes: Uint8Array): Promise<void> {
  const db = await openDb();
  await new Promise<void>((resolve, reject) => {
    const tx = db.transaction(STORE, 'readwrite');
    tx.objectStore(STORE).put(bytes, name);
    tx.oncomplete = () => resolve();
    tx.onerror = () => reject(tx.error ?? new Error('IndexedDB write failed'));
  });
  db.close();
}

/** Deletes every saved file whose name `keep` does not hold; returns the names deleted. */
export async function pruneFiles(keep: ReadonlySet<string>): Promise<string[]> {
  const db = await openDb();
  const deleted: string[] = [];
  await new Promise<void>((resolve, reject) => {
    const tx = db.transaction(STORE, 'readwrite');
    const request = tx.objectStore(STORE).openKeyCursor();
    request.onsuccess = () => {
      const cursor = request.result;
      if (!cursor) return;
      const name = String(cursor.key);
      if (!keep.has(name)) {
        tx.objectStore(STORE).delete(cursor.key);
        deleted.push(name);
      }
      cursor.continue();
    };
    tx.oncomplete = () => resolve();
    tx.onerror = () => reject(tx.error ?? new Error('IndexedDB prune failed'));
  });
  db.close();
  return deleted;
}

/** Every saved file, by name. */
export async function savedFiles(): Promise<Map<string, Uint8Array>> {
  const db = await openDb();
  const out = new Map<string, Uint8Array>();
  await new Promise<void>((resolve, reject) => {
    const tx = db.transaction(STORE, 'readonly');
    const request = tx.objectStore(STORE).openCursor();
    request.onsuccess = () => {
      const cursor = request.result;
      if (!cursor) return;
      out.set(String(cursor.key), cursor.value as Uint8Array);
      cursor.continue();
    };
    tx.oncomplete = () => resolve();
    tx.onerror = () => reject(tx.error ?? new Error('IndexedDB read failed'));
  });
  db.close();
  return out;
}
