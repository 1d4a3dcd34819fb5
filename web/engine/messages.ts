// Engine messages the page shows as well, in a module of their own so the page need not load the engine.

export const NO_GENERATOR_MESSAGE = 'This bundle has no text-to-motion generator; choose another bundle';
