// The VS Code side of maneuver's language server: start `maneuver lsp` (the `maneuver.command`
// setting) for .mnv files and let vscode-languageclient speak LSP to it over stdin and stdout.
const vscode = require("vscode");
const { LanguageClient } = require("vscode-languageclient/node");

let client;

function activate() {
  const [command, ...args] = vscode.workspace.getConfiguration("maneuver").get("command");
  client = new LanguageClient("maneuver", "maneuver", { command, args },
    { documentSelector: [{ scheme: "file", language: "mnv" }, { scheme: "untitled", language: "mnv" }] });
  return client.start();
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
