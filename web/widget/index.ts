// The widget's entry: `<script type="module" src=".../widget/motion-scribe.js">` defines <motion-scribe>.
import { MotionScribeElement } from './element';

export { MotionScribeElement };
export type { WidgetMotion, WidgetErrorDetail } from './element';
export type { GenerateOptions } from './request';
export type { ExportFormat, ExportOptions } from './exports';

if (!customElements.get('motion-scribe')) customElements.define('motion-scribe', MotionScribeElement);

declare global {
  interface HTMLElementTagNameMap { 'motion-scribe': MotionScribeElement }
}
