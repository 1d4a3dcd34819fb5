import { StrictMode } from 'react';
import { createRoot } from 'react-dom/client';
import { measurePhase } from '../engine/phases';
import { App } from './App';
import './app.css';
import { startEngine } from './useEngine';

measurePhase('app script', 0);
startEngine(window.location.search);

createRoot(document.getElementById('root')!).render(
  <StrictMode>
    <App />
  </StrictMode>,
);
