// The first-run guide (issue 23): three steps atop the side panel (bodies, markers and loops,
// Transfer) until "Got it", remembered in localStorage; the help's button shows them again.
const KEY = 'garment-transfer:guide';

export interface FirstStepsDom {
  guide: HTMLElement;
  close: HTMLElement;
  show: HTMLElement;
}

export function mountFirstSteps(dom: FirstStepsDom, onShow: () => void): void {
  let dismissed = false;
  try {
    dismissed = localStorage.getItem(KEY) === 'dismissed';
  } catch {
    // no storage (private mode): shown each visit
  }
  dom.guide.hidden = dismissed;
  dom.close.addEventListener('click', () => {
    dom.guide.hidden = true;
    try {
      localStorage.setItem(KEY, 'dismissed');
    } catch {
      // no storage: hidden for this visit
    }
  });
  dom.show.addEventListener('click', () => {
    dom.guide.hidden = false;
    onShow();
    dom.guide.scrollIntoView({ block: 'start' });
  });
}
