import { StrictMode } from 'react';
import { createRoot } from 'react-dom/client';
import { measurePhase } from '../engine/phases';
import { App } from './App';
import './app.css';

measurePhase('app script', 0);

createRoot(document.getElementById('root')!).render(
  <StrictMode>
    <App />
  </StrictMode>,
);
