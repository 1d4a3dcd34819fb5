import type { IncomingMessage } from 'node:http';
import type { Plugin } from 'vite';

export const PRECOMPRESSED: { folders: string[]; types: Record<string, string> };
export function writePrecompressed(outDir: string): string[];
export function precompressedFor(outDir: string, base: string, request: Pick<IncomingMessage, 'method' | 'url' | 'headers'>): { file: string; type: string } | null;
export function precompressedFiles(): Plugin;
