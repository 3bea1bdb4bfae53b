// Reading a dropped .zip (issue 20: a .gltf with its buffers and textures comes zipped): the central
// directory read from the end of the archive, each entry stored or deflated (inflated by the
// browser's own DecompressionStream). Zip64, encrypted and multi-disk archives are refused by name.

/** One file of an archive, its path inside it ('/'-separated) and its bytes. */
export interface ZipEntry {
  path: string;
  bytes: Uint8Array;
}

/** A zip that cannot be read, with why. */
export class ZipError extends Error {
  constructor(archive: string, why: string) {
    super(`${archive}: ${why}`);
    this.name = 'ZipError';
  }
}

const END_OF_DIRECTORY = 0x06054b50;
const DIRECTORY_ENTRY = 0x02014b50;
const LOCAL_HEADER = 0x04034b50;

/** The files of the zip `bytes` (`archive` names it in errors); folders and empty names left out. */
export async function readZip(bytes: Uint8Array, archive: string): Promise<ZipEntry[]> {
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const end = findEndOfDirectory(view);
  if (end < 0) throw new ZipError(archive, 'not a zip archive (no end of central directory)');
  if (view.getUint16(end + 4, true) !== 0 || view.getUint16(end + 6, true) !== 0) throw new ZipError(archive, 'a multi-part zip archive is not supported');
  const count = view.getUint16(end + 10, true);
  const offset = view.getUint32(end + 16, true);
  if (count === 0xffff || offset === 0xffffffff) throw new ZipError(archive, 'a Zip64 archive is not supported; zip it without Zip64 (under 4 GB, 65,535 files)');
  const decoder = new TextDecoder();
  const entries: ZipEntry[] = [];
  let at = offset;
  for (let k = 0; k < count; k++) {
    if (at + 46 > view.byteLength || view.getUint32(at, true) !== DIRECTORY_ENTRY) throw new ZipError(archive, `its central directory is damaged at entry ${k + 1}`);
    const flags = view.getUint16(at + 8, true);
    const method = view.getUint16(at + 10, true);
    const compressedSize = view.getUint32(at + 20, true);
    const size = view.getUint32(at + 24, true);
    const nameLength = view.getUint16(at + 28, true);
    const extraLength = view.getUint16(at + 30, true);
    const commentLength = view.getUint16(at + 32, true);
    const local = view.getUint32(at + 42, true);
    const path = decoder.decode(bytes.subarray(at + 46, at + 46 + nameLength));
    at += 46 + nameLength + extraLength + commentLength;
    if (path.endsWith('/') || path === '') continue;
    if (flags & 1) throw new ZipError(archive, `${path} is encrypted`);
    if (local + 30 > view.byteLength || view.getUint32(local, true) !== LOCAL_HEADER) throw new ZipError(archive, `${path}: its local header is damaged`);
    const start = local + 30 + view.getUint16(local + 26, true) + view.getUint16(local + 28, true);
    if (start + compressedSize > view.byteLength) throw new ZipError(archive, `${path} runs past the end of the archive`);
    const stored = bytes.subarray(start, start + compressedSize);
    let data: Uint8Array;
    if (method === 0) data = stored.slice();
    else if (method === 8) data = await inflate(stored, archive, path);
    else throw new ZipError(archive, `${path} is compressed by method ${method}; only stored and deflate are supported`);
    if (data.length !== size) throw new ZipError(archive, `${path} unpacks to ${data.length} bytes, its header says ${size}`);
    entries.push({ path, bytes: data });
  }
  return entries;
}

/** The offset of the end-of-central-directory record, searched backwards over its comment; -1 when none. */
function findEndOfDirectory(view: DataView): number {
  for (let at = view.byteLength - 22; at >= Math.max(0, view.byteLength - 22 - 0xffff); at--) {
    if (view.getUint32(at, true) === END_OF_DIRECTORY) return at;
  }
  return -1;
}

async function inflate(stored: Uint8Array, archive: string, path: string): Promise<Uint8Array> {
  try {
    const stream = new Blob([stored as BlobPart]).stream().pipeThrough(new DecompressionStream('deflate-raw'));
    return new Uint8Array(await new Response(stream).arrayBuffer());
  } catch (error) {
    throw new ZipError(archive, `${path} does not inflate (${error instanceof Error ? error.message : String(error)})`);
  }
}

const MESH = /\.(obj|glb|gltf)$/i;

/**
 * Names for files that came in folders (a zip's entries, a dropped folder's files): each relative to
 * the shallowest folder that holds a mesh, so that a mesh's own name is bare (as the job names
 * dropped files) and its side files keep the relative paths it names them by ("textures/a.png").
 * Files outside that folder keep their base name.
 */
export function relativeNames(paths: string[]): string[] {
  const folderOf = (p: string) => (p.includes('/') ? p.slice(0, p.lastIndexOf('/') + 1) : '');
  const meshFolders = paths.filter((p) => MESH.test(p)).map(folderOf);
  const root = meshFolders.length > 0 ? meshFolders.reduce((a, b) => (b.length < a.length ? b : a)) : null;
  return paths.map((p) => {
    if (root !== null && p.startsWith(root)) return p.slice(root.length);
    return p.slice(p.lastIndexOf('/') + 1);
  });
}
