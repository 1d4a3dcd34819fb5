export const CSP_DIRECTIVES: Record<string, string[]>;
export function contentSecurityPolicy(extraScripts?: string[]): string;
