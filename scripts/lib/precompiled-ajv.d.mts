// Types for precompiled-ajv.mjs, which vite.config.ts and vite.widget.config.ts import.
import type { Plugin } from 'vite';
export function precompiledAjv(): Plugin;
