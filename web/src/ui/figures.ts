// The figures panel under each viewport: each mesh's figures from the solver's `inspect`.
import type { MeshInfo } from '../solver/protocol';

const integer = new Intl.NumberFormat('en-US');
const decimal = new Intl.NumberFormat('en-US', { maximumSignificantDigits: 4 });

/** Label and formatted value of each figure, in display order. */
export function figureRows(info: MeshInfo): [label: string, value: string][] {
  const size = info.bbox_max.map((max, axis) => max - (info.bbox_min[axis] as number));
  return [
    ['vertices', integer.format(info.vertices)],
    ['triangles', integer.format(info.triangles)],
    ['components', integer.format(info.components)],
    ['boundary loops', integer.format(info.boundary_loops)],
    ['non-manifold edges', integer.format(info.non_manifold_edges)],
    ['degenerate triangles', integer.format(info.degenerate_triangles)],
    ['closed', info.closed ? 'yes' : 'no'],
    ['UVs', info.has_uvs ? `${integer.format(info.uv_wedges)} wedges` : 'none'],
    ['texture in file', info.has_texture ? 'yes' : 'no'],
    ['size (x × y × z)', size.map((extent) => decimal.format(extent)).join(' × ')],
    ['diagonal', decimal.format(info.diagonal)],
  ];
}

export function renderFigures(container: HTMLElement, meshes: { role: string; info: MeshInfo }[]): void {
  container.replaceChildren(
    ...meshes.map(({ role, info }) => {
      const block = document.createElement('div');
      block.className = 'mesh';
      block.dataset.mesh = info.name;
      const title = document.createElement('h3');
      title.textContent = `${info.name} (${role})`;
      title.title = title.textContent;
      const list = document.createElement('dl');
      for (const [label, value] of figureRows(info)) {
        const term = document.createElement('dt');
        term.textContent = label;
        const detail = document.createElement('dd');
        detail.textContent = value;
        detail.dataset.figure = label;
        list.append(term, detail);
      }
      block.append(title, list);
      for (const warning of info.warnings) {
        const note = document.createElement('p');
        note.className = 'warning';
        note.textContent = warning;
        block.append(note);
      }
      return block;
    }),
  );
}
