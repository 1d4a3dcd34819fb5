// Hands a file to the browser's download.
/** The object URL is kept a while after the click: a large file (a video) may still be being saved. */
export function download(data: BlobPart, name: string, type: string): void {
  const link = document.createElement('a');
  link.href = URL.createObjectURL(new Blob([data], { type }));
  link.download = name;
  link.click();
  setTimeout(() => URL.revokeObjectURL(link.href), 10_000);
}
