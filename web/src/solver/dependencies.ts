// Which side files a mesh file names, so the worker can fetch them before the core reads the mesh:
// a .gltf's buffers and images, an .obj's material libraries, an .mtl's base-colour map. This is not
// a mesh parser (the core is): it only reads the few lines or JSON keys that name other files.

const textDecoder = new TextDecoder();

/** The files `name` refers to, as written in it (relative references, data: URIs left out). */
export function referencedFiles(name: string, bytes: Uint8Array): string[] {
  const ext = extensionOf(name);
  if (ext === 'gltf') return gltfReferences(textDecoder.decode(bytes));
  if (ext === 'obj') return directiveArguments(textDecoder.decode(bytes), 'mtllib', true);
  if (ext === 'mtl') return directiveArguments(textDecoder.decode(bytes), 'map_kd', false);
  return [];
}

export function extensionOf(name: string): string {
  const base = name.split(/[?#]/, 1)[0] ?? name;
  const dot = base.lastIndexOf('.');
  return dot < 0 ? '' : base.slice(dot + 1).toLowerCase();
}

/** The last path segment of a URL or path, URI-decoded. */
export function fileNameOf(uri: string): string {
  const path = uri.split(/[?#]/, 1)[0] ?? uri;
  const segment = path.slice(path.lastIndexOf('/') + 1);
  try {
    return decodeURIComponent(segment);
  } catch {
    return segment;
  }
}

function gltfReferences(text: string): string[] {
  let json: unknown;
  try {
    json = JSON.parse(text);
  } catch {
    return []; // the core reports the broken JSON with its own message
  }
  const uris: string[] = [];
  for (const key of ['buffers', 'images'] as const) {
    const list = (json as Record<string, unknown>)[key];
    if (!Array.isArray(list)) continue;
    for (const item of list) {
      const uri = (item as { uri?: unknown } | null)?.uri;
      if (typeof uri === 'string' && !uri.startsWith('data:')) uris.push(decodeUri(uri));
    }
  }
  return unique(uris);
}

/**
 * Arguments of a directive such as `mtllib a.mtl b.mtl` or `map_Kd -s 1 1 1 skin.png`.
 * `all`: every argument is a file (mtllib); otherwise only the last one is (options come first).
 */
function directiveArguments(text: string, directive: string, all: boolean): string[] {
  const files: string[] = [];
  for (const rawLine of text.split(/\r?\n/)) {
    const line = rawLine.trim();
    const space = line.search(/\s/);
    if (space < 0 || line.slice(0, space).toLowerCase() !== directive) continue;
    const args = line.slice(space).trim().split(/\s+/).filter((arg) => arg.length > 0);
    if (all) files.push(...args);
    else if (args.length > 0) files.push(args[args.length - 1] as string);
  }
  return unique(files.map((file) => file.replace(/\\/g, '/')));
}

function decodeUri(uri: string): string {
  try {
    return decodeURIComponent(uri);
  } catch {
    return uri;
  }
}

function unique(items: string[]): string[] {
  return [...new Set(items)];
}
