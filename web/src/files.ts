// Files the user dropped or picked: kept in the page (never uploaded), by name, so the job can name
// them (a dropped mesh's URI is its file name) and a .gltf or .obj finds its side files by name.
// `assignDrop` decides which slot each dropped mesh goes to.
import { extensionOf, referencedFiles } from './solver/dependencies';

export const MESH_EXTENSIONS = ['obj', 'glb', 'gltf'] as const;
export const SIDE_FILE_EXTENSIONS = ['bin', 'mtl', 'png', 'jpg', 'jpeg', 'webp', 'ktx2'] as const;

export type Slot = 'source_body' | 'garments' | 'target_body';

/** Names that read as clothing go to the garments slot. */
const GARMENT_NAME = /shirt|dress|pant|trouser|skirt|short|garment|cloth|jacket|coat|hood|sweater|vest|top|sock|glove|hat|scarf|cape|robe/i;

export interface DropPlan {
  /** Mesh files and their slots, in drop order. */
  meshes: { name: string; slot: Slot }[];
  jobs: string[];
  sideFiles: string[];
  /** Files the app cannot use (named in an error). */
  unknown: string[];
}

/**
 * Which slot each dropped file fills. Garment-like names go to the garments; one other mesh goes to
 * the body of the side it was dropped on; several (or one dropped elsewhere) fill the source body,
 * then the target body, in drop order.
 */
export function assignDrop(names: readonly string[], droppedOn: 'source' | 'target' | null): DropPlan {
  const plan: DropPlan = { meshes: [], jobs: [], sideFiles: [], unknown: [] };
  const isGarment = (name: string) => GARMENT_NAME.test(name.replace(/\.[^.]*$/, ''));
  const bodies = names.filter((name) => (MESH_EXTENSIONS as readonly string[]).includes(extensionOf(name)) && !isGarment(name));
  // Two bodies at once fill both slots, wherever they were dropped.
  const side = bodies.length > 1 ? null : droppedOn;
  let nextBody: Slot = side === 'target' ? 'target_body' : 'source_body';
  for (const name of names) {
    const ext = extensionOf(name);
    if (name.toLowerCase().endsWith('.job.json') || ext === 'json') plan.jobs.push(name);
    else if ((SIDE_FILE_EXTENSIONS as readonly string[]).includes(ext)) plan.sideFiles.push(name);
    else if ((MESH_EXTENSIONS as readonly string[]).includes(ext)) {
      if (isGarment(name)) {
        plan.meshes.push({ name, slot: 'garments' });
      } else {
        plan.meshes.push({ name, slot: nextBody });
        if (side === null) nextBody = 'target_body';
      }
    } else plan.unknown.push(name);
  }
  return plan;
}

export class LocalFiles {
  private readonly files = new Map<string, Uint8Array>();

  has(name: string): boolean {
    return this.files.has(name);
  }

  /** A copy of the file's bytes (the solver client transfers what it is handed). */
  get(name: string): Uint8Array | undefined {
    return this.files.get(name)?.slice();
  }

  set(name: string, bytes: Uint8Array): void {
    this.files.set(name, bytes);
  }

  names(): string[] {
    return [...this.files.keys()];
  }

  /** Copies of every file except `name` (a mesh's possible side files). */
  othersThan(name: string): Record<string, Uint8Array> {
    const out: Record<string, Uint8Array> = {};
    for (const [other, bytes] of this.files) if (other !== name && !MESH_EXTENSIONS.includes(extensionOf(other) as never)) out[other] = bytes.slice();
    return out;
  }

  /** Copies of the files a job may ask for: every file, by name. */
  all(): Record<string, Uint8Array> {
    const out: Record<string, Uint8Array> = {};
    for (const [name, bytes] of this.files) out[name] = bytes.slice();
    return out;
  }
}

/**
 * The stored files a job still needs (issue 20: the autosave prunes the rest): the `named` files
 * (the job's meshes and textures that are dropped files) and, transitively, what each of them names
 * (a .gltf's buffers and images, an .obj's .mtl, an .mtl's map), each relative to the folder of the
 * file that names it. `bytesOf(name)` gives a stored file's bytes, or undefined.
 */
export function filesNeeded(named: readonly string[], bytesOf: (name: string) => Uint8Array | undefined): Set<string> {
  const needed = new Set<string>();
  const queue = [...named];
  while (queue.length > 0) {
    const name = queue.pop() as string;
    if (needed.has(name)) continue;
    const bytes = bytesOf(name);
    if (!bytes) continue;
    needed.add(name);
    const folder = name.includes('/') ? name.slice(0, name.lastIndexOf('/') + 1) : '';
    for (const reference of referencedFiles(name, bytes)) queue.push(folder + reference);
  }
  return needed;
}
