// Share links: the whole job in the URL's hash, deflated (fflate) and base64url-encoded, so a link
// opens the same state on any host that serves the app; the meshes travel by URI (presets, public/
// files, https URLs), never by content. The hash is never sent to the server.
import { deflateSync, inflateSync, strFromU8, strToU8 } from 'fflate';
import { type Job, JobFormatError, checkJob, serialiseJob } from './job/job';

const PREFIX = 'job=';

export function encodeJob(job: Job): string {
  const packed = deflateSync(strToU8(JSON.stringify(JSON.parse(serialiseJob(job)))), { level: 9 });
  return PREFIX + toBase64Url(packed);
}

/** The job in a URL hash (`#job=...`), or null when the hash holds none. @throws JobFormatError */
export function decodeJobHash(hash: string): Job | null {
  const body = hash.startsWith('#') ? hash.slice(1) : hash;
  if (!body.startsWith(PREFIX)) return null;
  let text: string;
  try {
    text = strFromU8(inflateSync(fromBase64Url(body.slice(PREFIX.length))));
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

/** `pageUrl` with the job in its hash. */
export function shareUrl(pageUrl: string, job: Job): string {
  const url = new URL(pageUrl);
  url.search = '';
  url.hash = encodeJob(job);
  return url.href;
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
