// The pages outside Vite's HTML pipeline (public/, copied as they are) carry scripts/lib/csp.mjs's policy in a
// <meta>, and run no inline script, which the policy would block (e2e/privacy.spec.ts runs them under it).
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { describe, expect, it } from 'vitest';
import { contentSecurityPolicy } from '../../scripts/lib/csp.mjs';

const ROOT = path.resolve(__dirname, '../..');

describe.each(['public/embed.html', 'public/widget-demo.html'])('%s', (file) => {
  const html = readFileSync(path.join(ROOT, file), 'utf8');
  it('carries the policy in a <meta>', () => {
    const metas = [...html.matchAll(/<meta http-equiv="Content-Security-Policy" content="([^"]*)"/g)].map((m) => m[1]);
    expect(metas).toEqual([contentSecurityPolicy()]);
  });
  it('has no inline script', () => {
    const scripts = [...html.matchAll(/<script\b([^>]*)>([\s\S]*?)<\/script>/g)];
    expect(scripts.length).toBeGreaterThan(0);
    for (const [, attrs, body] of scripts) {
      expect(attrs).toMatch(/\ssrc="/);
      expect(body.trim()).toBe('');
    }
  });
});
