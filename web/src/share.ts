// Share links: the whole job in the URL's hash, deflated (fflate) and base64url-encoded, so a link
// opens the same state on any host that serves the app; the meshes travel by URI (presets, public/
// files, https URLs), never by content. The hash is never sent to the server. Files the user dropped
// are linked by name and SHA-256 (`&sha256=name:hex,...` after the job): the page that opens the link
// asks for exactly those files and refuses one whose content differs.
import { deflateSync, inflateSync, strFromU8, strToU8 } from 'fflate';
import { type Job, JobFormatError, checkJob, serialiseJob } from './job/job';

const PREFIX = 'job=';
const FILES = '&sha256=';

/** Dropped files a link names: file name -> SHA-256 as 64 hex digits. */
export type FileHashes = Record<string, string>;

export function encodeJob(job: Job): string {
  const packed = deflateSync(strToU8(JSON.stringify(JSON.parse(serialiseJob(job)))), { level: 9 });
  return PREFIX + toBase64Url(packed);
}

/** The job in a URL hash (`#job=...`), or null when the hash holds none. @throws JobFormatError */
export function decodeJobHash(hash: string): Job | null {
  return decodeShareHash(hash)?.job ?? null;
}

/** The job and the dropped files' hashes in a URL hash, or null when it holds no job. @throws JobFormatError */
export function decodeShareHash(hash: string): { job: Job; files: FileHashes } | null {
  const body = hash.startsWith('#') ? hash.slice(1) : hash;
  if (!body.startsWith(PREFIX)) return null;
  const filesAt = body.indexOf(FILES);
  const packed = filesAt < 0 ? body.slice(PREFIX.length) : body.slice(PREFIX.length, filesAt);
  const files: FileHashes = {};
  if (filesAt >= 0) {
    for (const entry of body.slice(filesAt + FILES.length).split(',')) {
      const split = entry.lastIndexOf(':');
      const name = split > 0 ? decodeURIComponent(entry.slice(0, split)) : '';
      const digest = split > 0 ? entry.slice(split + 1) : '';
      if (!name || !/^[0-9a-f]{64}$/.test(digest)) throw new JobFormatError(`the link's file list is damaged at "${entry.slice(0, 40)}" (expected name:sha256)`);
      files[name] = digest;
    }
  }
  return { job: decodeJob(packed), files };
}

function decodeJob(packed: string): Job {
  let text: string;
  try {
    text = strFromU8(inflateSync(fromBase64Url(packed)));
  } catch (error) {
    throw new JobFormatError(`the link's job is damaged (${(error as Error).message}); was the link cut short?`);
  }
  let json: unknown;
  try {
    json = JSON.parse(text);
  } catch (error) {
    throw new JobFormatError(`the link's job is not JSON: ${(error as Error).message}`);
  }
  return checkJob(json, 'the link');
}

/** `pageUrl` with the job in its hash, and the dropped files it names by name and hash. */
export function shareUrl(pageUrl: string, job: Job, files: FileHashes = {}): string {
  const url = new URL(pageUrl);
  url.search = '';
  const names = Object.keys(files).sort();
  const list = names.map((name) => `${encodeURIComponent(name).replace(/[,:]/g, (c) => `%${c.charCodeAt(0).toString(16).toUpperCase()}`)}:${files[name]}`).join(',');
  url.hash = encodeJob(job) + (names.length > 0 ? FILES + list : '');
  return url.href;
}

/** SHA-256 of `bytes` as 64 hex digits (WebCrypto: only on https and localhost pages). */
export async function sha256Hex(bytes: Uint8Array): Promise<string> {
  if (!globalThis.crypto?.subtle) throw new Error('this page has no WebCrypto (it is not served over https or from localhost)');
  const digest = new Uint8Array(await crypto.subtle.digest('SHA-256', bytes as BufferSource));
  return [...digest].map((b) => b.toString(16).padStart(2, '0')).join('');
}

function toBase64Url(bytes: Uint8Array): string {
  let binary = '';
  for (let k = 0; k < bytes.length; k += 0x8000) binary += String.fromCharCode(...bytes.subarray(k, k + 0x8000));
  return btoa(binary).replace(/\+/g, '-').replace(/\//g, '_').replace(/=+$/, '');
}

function fromBase64Url(text: string): Uint8Array {
  const base64 = text.replace(/-/g, '+').replace(/_/g, '/');
  const binary = atob(base64 + '='.repeat((4 - (base64.length % 4)) % 4));
  const bytes = new Uint8Array(binary.length);
  for (let k = 0; k < binary.length; k++) bytes[k] = binary.charCodeAt(k);
  return bytes;
}
