// Autosave: the job in localStorage after every change, the dropped files in IndexedDB (they can be
// megabytes), so a reload restores the session. Failures (private mode, quota) are reported once and
// never stop the app.
import { type Job, parseJob, serialiseJob } from './job/job';

const JOB_KEY = 'garment-transfer:job';
const DB_NAME = 'garment-transfer';
const STORE = 'files';

export function saveJob(job: Job): void {
  localStorage.setItem(JOB_KEY, serialiseJob(job));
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
